// The library API's up-front memory check (docs/robustness.md "Memory, checked before
// allocating"): the constructor and Set refuse settings whose frame would not fit, naming the
// key, and a refused Set leaves the renderer at its previous settings.
#include <gtest/gtest.h>
#include <holo/holo.h>
#include <stdlib.h>

#include <string>

namespace {

// HOLO_MEMORY_BYTES stands in for a smaller machine while the object lives.
struct MemoryLimit {
    explicit MemoryLimit(const char* bytes) { ::setenv("HOLO_MEMORY_BYTES", bytes, 1); }
    ~MemoryLimit() { ::unsetenv("HOLO_MEMORY_BYTES"); }
};

std::string Refusal(const auto& call) {
    try {
        call();
    } catch (const holo::Error& e) {
        return e.what();
    }
    return "";
}

TEST(Api, ConstructorAndSetRefuseFramesThatDoNotFitInMemory) {
    MemoryLimit limit("100000000");
    const std::string big = Refusal([] { holo::Renderer({"slm.width=2048", "slm.height=2048", "render.points=1000000"}); });
    EXPECT_NE(big.find("render.points = 1000000 at 2048 x 2048"), std::string::npos) << big;
    EXPECT_NE(big.find("needs about"), std::string::npos) << big;

    holo::Renderer renderer({"slm.width=96", "slm.height=64", "render.points=100"});
    const std::size_t before = renderer.RequiredBytes();
    const std::string set = Refusal([&] { renderer.Set("render.points=100000000"); });
    EXPECT_NE(set.find("render.points = 100000000"), std::string::npos) << set;
    EXPECT_EQ(renderer.RequiredBytes(), before);  // still at its previous settings
    EXPECT_EQ(renderer.Width(), 96);
}

}  // namespace
