#include "holo/gpu/device_choice.h"

#include <gtest/gtest.h>

#include "holo/io/test_support.h"
#include "holo/util/error.h"

namespace holo {
namespace {

// A node as a launcher sees it: lavapipe first (the loader's order is the ICDs'), four GPUs
// of which one lacks what holo needs, an integrated GPU.
std::vector<GpuDeviceInfo> Node() {
    const std::string h100 = "GPU rays (ray-tracing pipeline) yes, ray queries no, mesh splat yes";
    return {{"llvmpipe (LLVM 15.0.6, 256 bits)", 3, "", "GPU rays (ray-tracing pipeline) yes"},
            {"NVIDIA H100 80GB HBM3", 0, "", h100},
            {"NVIDIA H100 80GB HBM3", 0, "", h100},
            {"Old GPU", 0, "needs Vulkan 1.3 and shaderFloat64", ""},
            {"NVIDIA H100 80GB HBM3", 0, "", h100},
            {"AMD Radeon Graphics (RADV)", 1, "", "GPU rays (ray-tracing pipeline) yes"}};
}

TEST(GpuDeviceChoice, AutoTakesTheBestKindAndSpreadsTheRanks) {
    const std::vector<GpuDeviceInfo> node = Node();
    EXPECT_EQ(ChooseGpuDevice(node, "auto", 0), 1u);
    EXPECT_EQ(ChooseGpuDevice(node, "auto", 1), 2u);
    EXPECT_EQ(ChooseGpuDevice(node, "auto", 2), 4u);  // the unusable one is passed over
    EXPECT_EQ(ChooseGpuDevice(node, "auto", 3), 1u);  // four ranks on three GPUs: round robin
    EXPECT_EQ(ChooseGpuDevice(node, "auto", -1), 1u);
    // Without GPUs: the CPU device; with nothing usable, none (the backend says why).
    EXPECT_EQ(ChooseGpuDevice({node[0], node[3]}, "auto", 5), 0u);
    EXPECT_EQ(ChooseGpuDevice({node[3]}, "auto", 0), std::nullopt);
    EXPECT_EQ(ChooseGpuDevice({}, "auto", 0), std::nullopt);
}

TEST(GpuDeviceChoice, ByIndexOrName) {
    const std::vector<GpuDeviceInfo> node = Node();
    EXPECT_EQ(ChooseGpuDevice(node, "0", 2), 0u);  // an explicit choice ignores the rank
    EXPECT_EQ(ChooseGpuDevice(node, "4", 0), 4u);
    EXPECT_EQ(ChooseGpuDevice(node, "h100", 3), 1u);  // the first whose name contains it, any case
    EXPECT_EQ(ChooseGpuDevice(node, "RADV", 0), 5u);
    EXPECT_EQ(ChooseGpuDevice(node, "llvmpipe", 0), 0u);
}

TEST(GpuDeviceChoice, ANameOrIndexThatFitsNothingIsAnInputError) {
    const std::vector<GpuDeviceInfo> node = Node();
    for (const char* choice : {"6", "99999999999999999999999", "3", "Old GPU", "RTX 4090"}) {
        try {
            ChooseGpuDevice(node, choice, 0);
            ADD_FAILURE() << choice << " was accepted";
        } catch (const InputError& e) {
            const std::string message = e.what();
            EXPECT_NE(message.find(fmt::format("render.device = \"{}\"", choice)), std::string::npos) << message;
            EXPECT_NE(message.find("[1] NVIDIA H100 80GB HBM3"), std::string::npos) << message;
            EXPECT_EQ(message.find('\n'), std::string::npos) << message;  // one line
        }
    }
}

TEST(GpuDeviceChoice, LauncherLocalRank) {
    const testing::ScopedEnvironment ompi("OMPI_COMM_WORLD_LOCAL_RANK", nullptr);
    const testing::ScopedEnvironment mpich("MPI_LOCALRANKID", nullptr);
    const testing::ScopedEnvironment slurm("SLURM_LOCALID", nullptr);
    EXPECT_EQ(LauncherLocalRank(), 0);
    {
        const testing::ScopedEnvironment rank("SLURM_LOCALID", "3");
        EXPECT_EQ(LauncherLocalRank(), 3);
        const testing::ScopedEnvironment first("OMPI_COMM_WORLD_LOCAL_RANK", "2");  // Open MPI's comes first
        EXPECT_EQ(LauncherLocalRank(), 2);
    }
    const testing::ScopedEnvironment bad("MPI_LOCALRANKID", "two");
    EXPECT_THROW(LauncherLocalRank(), InputError);
}

TEST(GpuDeviceChoice, Description) {
    const std::string text = DescribeGpuDevices(Node(), 2);
    EXPECT_NE(text.find("* [2] NVIDIA H100 80GB HBM3 (discrete GPU)\n      GPU rays (ray-tracing pipeline) yes, ray "
                        "queries no, mesh splat yes\n"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("  [0] llvmpipe (LLVM 15.0.6, 256 bits) (CPU)\n"), std::string::npos) << text;
    EXPECT_NE(text.find("  [3] Old GPU (discrete GPU): unusable, needs Vulkan 1.3 and shaderFloat64\n"),
              std::string::npos)
        << text;
}

}  // namespace
}  // namespace holo
