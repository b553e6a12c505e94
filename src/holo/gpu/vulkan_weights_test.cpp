// render.visibility_weight with the GPU's rays and the splat's preparation on the device
// (docs/gpu.md "Preparation on the device"): prepare.comp weights the amplitudes of the
// projection's own points by their masks (occlusion_math.h VisibilityWeight, the CPU's
// ApplyVisibilityWeights' function), so that no point goes up for the splat, and the phase maps
// are those of the upload, whose amplitudes the host weighted. Small sizes, for lavapipe in CI.
// Where no device prepares (or holo was built without HOLO_VULKAN) every test says so and is
// skipped.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <string>

#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/pipeline/frame_backend.h"

namespace holo {
namespace {

// As vulkan_backend_test.cpp: the driver's JIT and allocations do not suit AddressSanitizer.
#if defined(__SANITIZE_ADDRESS__)
#define HOLO_REQUIRE_DEVICE_PREPARE() \
    GTEST_SKIP() << "Vulkan tests run in the Release build (scripts/test.sh), not under AddressSanitizer"
#else
#define HOLO_REQUIRE_DEVICE_PREPARE()          \
    if (!VulkanDevicePrepareProblem().empty()) \
    GTEST_SKIP() << "no preparation on the device: " << VulkanDevicePrepareProblem()
#endif

const char* const kChannelNames[] = {"r", "g", "b"};
const char* const kFrameNames[] = {"000", "001"};

// `holo render --backend vulkan --set render.rays=gpu`, two frames of 300 points at 64 x 36,
// with HOLO_VULKAN_PREPARE=gpu and the given extra settings and environment; the run's
// timings.json.
std::string Render(const std::filesystem::path& out, const std::string& sets, const std::string& env) {
    const testing::CommandRun run = testing::RunCommand(
        fmt::format("HOLO_VULKAN_PREPARE=gpu {} {} render --backend vulkan --set render.rays=gpu "
                    "--set slm.width=64 --set slm.height=36 --points 300 --frames 2 {} --out {}",
                    env, HOLO_BINARY, sets, out.string()));
    EXPECT_EQ(run.status, 0) << run.out;
    return testing::ReadText((out / "timings.json").string());
}

// Phase levels (every channel, both frames) that differ between two runs' PNGs.
std::size_t DifferingLevels(const std::filesystem::path& a, const std::filesystem::path& b) {
    std::size_t differ = 0;
    for (const char* channel : kChannelNames)
        for (const char* f : kFrameNames) {
            const std::string name = fmt::format("phase_{}_{}.png", channel, f);
            const Image x = ReadPng((a / name).string()), y = ReadPng((b / name).string());
            EXPECT_EQ(x.data8.size(), y.data8.size()) << name;
            for (std::size_t i = 0; i < x.data8.size() && i < y.data8.size(); ++i)
                differ += x.data8[i] != y.data8[i];
        }
    return differ;
}

// The weighted render on the device's points against the upload (HOLO_VULKAN_HOST_POINTS=1:
// the host's weighted amplitudes go up, and are not weighted again): the same phase PNGs to
// the byte, no point uploaded for the splat on the device path (timings.json has no
// splat_points_uploaded) and all 600 with the switch. The weights must matter here: the
// unweighted render (on the device's points too) differs, which is what the device path would
// give if prepare.comp skipped the weight.
// Measured on lavapipe (about 1 s a run): of the 13824 phase levels, 0 differ from the
// upload's, and 8961 (raycast) or 8794 (viewports:2) from the unweighted; with the weight
// skipped on the device, or applied again to the uploaded amplitudes, the test fails.
void WeightedRenderEqualsTheUpload(const std::string& scatter) {
    const testing::ScopedTempDir dir;
    const std::string weighted =
        fmt::format("--set render.scatter={} --set render.visibility_weight=true", scatter);
    const std::filesystem::path device = dir.Path() / "device", host = dir.Path() / "host",
                                plain = dir.Path() / "unweighted";
    const std::string timings = Render(device, weighted, "");
    const std::string hostTimings = Render(host, weighted, "HOLO_VULKAN_HOST_POINTS=1");
    if (timings.find("\"rays_device\": \"cpu\"") != std::string::npos)
        GTEST_SKIP() << "the Vulkan device has no ray tracing";
    Render(plain, fmt::format("--set render.scatter={}", scatter), "");
    EXPECT_NE(timings.find("\"splat_prepare\": \""), std::string::npos) << timings;
    EXPECT_EQ(timings.find("\"splat_prepare\": \"cpu\""), std::string::npos) << timings;
    EXPECT_EQ(timings.find("splat_points_uploaded"), std::string::npos) << timings;
    EXPECT_EQ(timings.find("occlusion_points_uploaded"), std::string::npos) << timings;
    EXPECT_NE(hostTimings.find("\"splat_points_uploaded\": 600"), std::string::npos) << hostTimings;
    for (const char* channel : kChannelNames)
        for (const char* f : kFrameNames) {
            const std::string name = fmt::format("phase_{}_{}.png", channel, f);
            EXPECT_EQ(testing::ReadText((device / name).string()), testing::ReadText((host / name).string()))
                << name;
        }
    const std::size_t fromUpload = DifferingLevels(device, host),
                      fromUnweighted = DifferingLevels(device, plain);
    fmt::print("render.scatter = {}: phase levels differing from the upload's {}, from the unweighted {}\n",
               scatter, fromUpload, fromUnweighted);
    EXPECT_EQ(fromUpload, 0u);
    EXPECT_GT(fromUnweighted, 0u);
}

TEST(VulkanWeights, RaycastOnTheDevicesPointsEqualsTheUpload) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    WeightedRenderEqualsTheUpload("raycast");
}

TEST(VulkanWeights, ViewportsOnTheDevicesPointsEqualsTheUpload) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    WeightedRenderEqualsTheUpload("viewports:2");
}

}  // namespace
}  // namespace holo
