// The Vulkan backend against the CPU backend on the same points and segment masks (issue 11):
// the WRP, the SLM field and the encoded phase levels, and a whole `holo render` of the demo
// scene both ways. Small sizes, for lavapipe in CI. Where no Vulkan device is present (or holo
// was built without HOLO_VULKAN) every test says so and is skipped.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <complex>
#include <filesystem>

#include "holo/encode/lut.h"
#include "holo/io/npy.h"
#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

// Under AddressSanitizer (scripts/sanitize.sh) the driver's own allocations (lavapipe, LLVM,
// glslang inside VkFFT) are reported as leaks that cannot be suppressed by name (no frame
// pointers), and its JIT runs many times slower: the Vulkan tests run in the Release pass of
// scripts/test.sh, and say so here.
#if defined(__SANITIZE_ADDRESS__)
#define HOLO_REQUIRE_VULKAN() \
    GTEST_SKIP() << "Vulkan tests run in the Release build (scripts/test.sh), not under AddressSanitizer"
#else
#define HOLO_REQUIRE_VULKAN()                                                   \
    do {                                                                        \
        const std::string problem = VulkanProblem();                            \
        if (!problem.empty()) GTEST_SKIP() << "no Vulkan backend: " << problem; \
    } while (0)
#endif

RunOptions Options(int width, int height, const std::vector<std::string>& sets = {}) {
    Config config;
    config.Set(fmt::format("slm.width={}", width));
    config.Set(fmt::format("slm.height={}", height));
    // The Vulkan backend propagates on the WRP grid: the CPU reference does the same.
    config.Set("propagate.padding=guard");
    for (const std::string& s : sets) config.Set(s);
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

// Points over the whole WRP grid (guard band included, some beyond it), depths over the
// default range, every channel, random phases; masks: all visible, none, and random subsets
// (a third each), so that every branch of the segment test runs.
struct TestPoints {
    HologramPoints points;
    std::vector<uint16_t> masks;
};
TestPoints MakePoints(const RunOptions& options, const WrpLayout& layout, int count, uint64_t seed) {
    testing::Lcg random(seed);
    TestPoints t;
    const double halfWidth = 0.55 * layout.grid.width * options.slm.pitch;
    const double halfHeight = 0.55 * layout.grid.height * options.slm.pitch;
    for (int n = 0; n < count; ++n) {
        const double x = (2.0 * random.Uniform() - 1.0) * halfWidth;
        const double y = (2.0 * random.Uniform() - 1.0) * halfHeight;
        // Some points on the WRP itself (d' = 0: a one-pixel disk), the rest over [0, d_max].
        const double depth = n % 17 == 0 ? 0.0 : random.Uniform() * options.hologram.dMax;
        const float amplitude = float(0.2 + random.Uniform());
        const float phase = float(6.283185307179586 * random.Uniform());
        t.points.push_back(x, y, depth, amplitude, phase, uint8_t(n % kChannels));
        const int kind = int(random.Next() >> 60) % 3;
        t.masks.push_back(kind == 0 ? kAllSegments : kind == 1 ? uint16_t(0) : uint16_t(random.Next() >> 48));
    }
    return t;
}

double RelativeL2(const ComplexPlane& test, const ComplexPlane& reference) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < test.size(); ++i) {
        num += std::norm(std::complex<double>(test.data[i]) - std::complex<double>(reference.data[i]));
        den += std::norm(std::complex<double>(reference.data[i]));
    }
    return std::sqrt(num / den);
}

// Fraction of pixels whose levels differ by at most one step on the 256-level circle.
double WithinOneLevel(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    std::size_t close = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const int d = std::abs(int(a[i]) - int(b[i]));
        close += std::min(d, 256 - d) <= 1;
    }
    return double(close) / double(a.size());
}

struct Frame {
    std::array<std::vector<uint8_t>, kChannels> levels;
    std::array<ComplexPlane, kChannels> fields;
    Stats stats;
};

Frame RunBackend(FrameBackend& backend, const TestPoints& t, bool propagate) {
    Frame f;
    KernelStats kernel;
    backend.Splat(t.points, t.masks.data(), kernel);
    if (propagate) backend.Propagate();
    backend.Encode(f.levels, &f.fields, f.stats);
    return f;
}

struct Variant {
    const char* name;
    std::vector<std::string> sets;
};

class VulkanAgainstCpu : public ::testing::TestWithParam<Variant> {};

// WRP (the SLM window of it, before propagation) and SLM field, all three channels, 600
// points with masks. Tolerance 1e-4 relative L2 (the issue's); measured on lavapipe
// (llvmpipe, Mesa 25.0.7, LLVM 15): at most 3.2e-6 on the WRP and 5.0e-6 on the SLM over
// the variants: the same float formulas summed in the same order; what differs is FMA
// contraction and the column offset (exact in double here, stepped in float by the CPU's
// vector loop). Levels: tolerance 99% within one step, measured 100%. double_phase: the
// fields are read back and coded on the host (docs/gpu.md).
TEST_P(VulkanAgainstCpu, FieldsAndLevels) {
    HOLO_REQUIRE_VULKAN();
    const RunOptions options = Options(96, 64, GetParam().sets);
    const WrpLayout layout = ChooseWrpLayout(options);
    const std::array<Lut, kChannels> luts{Lut::Linear(), Lut::Linear(), Lut::Linear()};
    const TestPoints t = MakePoints(options, layout, 600, 7);
    std::unique_ptr<FrameBackend> cpu = MakeCpuFrameBackend(options, layout, luts);
    std::unique_ptr<FrameBackend> gpu = MakeFrameBackend(
        [&] {
            RunOptions o = options;
            o.render.backend = RenderBackend::Vulkan;
            return o;
        }(),
        layout, luts);
    for (bool propagate : {false, true}) {
        const Frame reference = RunBackend(*cpu, t, propagate);
        const Frame test = RunBackend(*gpu, t, propagate);
        for (int c = 0; c < kChannels; ++c) {
            const double error = RelativeL2(test.fields[c], reference.fields[c]);
            RecordProperty(fmt::format("{}_{}_channel{}", GetParam().name, propagate ? "slm" : "wrp", c),
                           fmt::format("{:.3g}", error));
            fmt::print("{} {} channel {}: relative L2 {:.3g}\n", GetParam().name, propagate ? "SLM" : "WRP", c, error);
            EXPECT_LT(error, 1e-4) << (propagate ? "SLM" : "WRP") << " channel " << c;
            if (propagate) {
                // Measured: 100% of pixels within one step.
                const double within = WithinOneLevel(test.levels[c], reference.levels[c]);
                fmt::print("  levels within one step: {:.5f}\n", within);
                EXPECT_GE(within, 0.99) << "channel " << c;
            }
        }
        EXPECT_EQ(test.stats.labels.count("device"), 1u);
    }
}

INSTANTIATE_TEST_SUITE_P(Vulkan, VulkanAgainstCpu,
                         ::testing::Values(Variant{"accurate", {}}, Variant{"fast", {"hologram.trig=\"fast\""}},
                                           Variant{"inverse_r", {"hologram.inverse_r=true"}},
                                           Variant{"radius_half", {"hologram.radius_scale=0.5"}},
                                           Variant{"double_phase", {"encode.double_phase=true"}}),
                         [](const auto& info) { return std::string(info.param.name); });

// The frame renderer on the demo scene through both backends: the same points (the scene
// stages run on the CPU either way), the fields within 1e-4 (measured at most 3.8e-6 over
// two frames and three channels), the levels within one step for 99% (measured 100%).
TEST(VulkanFrame, DemoSceneThroughTheRenderer) {
    HOLO_REQUIRE_VULKAN();
    // The occlusion rays on Embree for both (render.rays): the splat is under test here, the
    // GPU's rays in vulkan_rays_test.cpp.
    RunOptions options = Options(160, 90, {"render.points=4000", "hologram.wrp=\"paper\"", "render.rays=\"cpu\""});
    FrameRenderer cpu(options, MakePointSource(options, ""));
    options.render.backend = RenderBackend::Vulkan;
    FrameRenderer gpu(options, MakePointSource(options, ""));
    for (int frame = 0; frame < 2; ++frame) {  // the second frame reuses every buffer
        FrameResult reference = cpu.Render(frame, true), test = gpu.Render(frame, true);
        for (int c = 0; c < kChannels; ++c) {
            const double error = RelativeL2(test.fields[c], reference.fields[c]);
            fmt::print("demo frame {} channel {}: relative L2 {:.3g}, within one level {:.5f}\n", frame, c, error,
                       WithinOneLevel(test.levels[c], reference.levels[c]));
            EXPECT_LT(error, 1e-4);
            EXPECT_GE(WithinOneLevel(test.levels[c], reference.levels[c]), 0.99);
        }
        for (const char* stage : {"gpu_splat", "gpu_propagate", "gpu_encode", "gpu_total"})
            EXPECT_EQ(test.stats.milliseconds.count(stage), 1u) << stage;
    }
}

// `holo render` of the demo scene at 320 x 180, --backend cpu and --backend vulkan: the
// phase PNGs within one step for 99% of pixels (measured 100%), the saved fields within 1e-4
// (measured 3.7e-6), and the device's name and GPU stage times in timings.json. 20000 points:
// about 25 s on lavapipe over two cores, most of it the splat.
TEST(VulkanCli, RenderDemoBothWays) {
    HOLO_REQUIRE_VULKAN();
    const std::filesystem::path root = testing::TestTempRoot() / "vulkan_render";
    std::filesystem::remove_all(root);
    const std::string common = "render --set slm.width=320 --set slm.height=180 --set propagate.padding=guard --set hologram.wrp=paper --set render.rays=cpu --points 20000 --save-field";
    for (const char* backend : {"cpu", "vulkan"}) {
        const testing::CommandRun run =
            testing::RunHolo(fmt::format("{} --backend {} --out {}", common, backend, (root / backend).string()));
        ASSERT_EQ(run.status, 0) << run.out;
    }
    const std::string timings = testing::ReadText((root / "vulkan" / "timings.json").string());
    EXPECT_NE(timings.find("\"device\""), std::string::npos) << timings;
    EXPECT_NE(timings.find("\"gpu_splat\""), std::string::npos) << timings;
    EXPECT_NE(testing::ReadText((root / "vulkan" / "holo.toml").string()).find("backend = \"vulkan\""),
              std::string::npos);
    const char* names = "rgb";
    for (int c = 0; c < kChannels; ++c) {
        const std::string png = fmt::format("phase_{}_000.png", names[c]);
        const Image a = ReadPng((root / "vulkan" / png).string()), b = ReadPng((root / "cpu" / png).string());
        const double within = WithinOneLevel(a.data8, b.data8);
        const std::string npy = fmt::format("field_{}_000.npy", names[c]);
        const double error = RelativeL2(ReadNpyComplexPlane((root / "vulkan" / npy).string()),
                                        ReadNpyComplexPlane((root / "cpu" / npy).string()));
        fmt::print("holo render channel {}: field relative L2 {:.3g}, levels within one step {:.5f}\n", names[c],
                   error, within);
        EXPECT_LT(error, 1e-4);
        EXPECT_GE(within, 0.99);
    }
}

// `holo field` (the built-in point cloud, channel g) both ways, propagated and not: within
// 1e-4 (measured 1.3e-6 on the SLM, 1.8e-6 on the WRP at 160 x 90).
TEST(VulkanCli, FieldBothWays) {
    HOLO_REQUIRE_VULKAN();
    const std::filesystem::path root = testing::TestTempRoot() / "vulkan_field";
    std::filesystem::create_directories(root);
    for (const char* propagate : {"", " --no-propagate"}) {
        for (const char* backend : {"cpu", "vulkan"}) {
            const testing::CommandRun run = testing::RunHolo(fmt::format(
                "field --points builtin --set slm.width=160 --set slm.height=90 --set propagate.padding=guard --set hologram.wrp=paper --backend {}{} --out {}", backend,
                propagate, (root / fmt::format("{}.npy", backend)).string()));
            ASSERT_EQ(run.status, 0) << run.out;
        }
        const double error = RelativeL2(ReadNpyComplexPlane((root / "vulkan.npy").string()),
                                        ReadNpyComplexPlane((root / "cpu.npy").string()));
        EXPECT_LT(error, 1e-4) << propagate;
    }
}

// Bad input: an unknown backend names the key; exit status 2, one line.
TEST(VulkanCli, UnknownBackendIsAnInputError) {
    const testing::CommandRun run = testing::RunHolo("render --backend metal --out /nonexistent/x");
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find("render.backend"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace holo
