// Issue 16: numbers at the edges of what the code after them can represent (Embree's
// coordinate range, int sizes, the memory estimates) are refused where they enter, naming the
// key: each test reproduces a fault a mutation run found (a crash in Embree, a wrapped size).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "holo/core/options.h"
#include "holo/io/test_support.h"
#include "holo/pipeline/sources.h"
#include "holo/scene/camera.h"
#include "holo/scene/load.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

namespace fs = std::filesystem;
using testing::ExpectInputError;
using testing::ScopedTempDir;

RunOptions Parse(const std::string& toml) {
    Config config = Config::FromString(toml, "run.toml");
    return ParseRunOptions(config);
}

TEST(Limits, HugeFiniteCameraAndLightCoordinatesNameTheirKey) {
    // 2e18 passed the finiteness check and tripped an assertion inside Embree.
    ExpectInputError([] { Parse("[scene]\ncamera_position = [2e18, 0, 0]\n"); },
                     {"scene.camera_position", "1e+08"});
    ExpectInputError([] { Parse("[scene]\ncamera_target = [0, -3e9, 0]\n"); }, {"scene.camera_target"});
    ExpectInputError([] { Parse("[[scene.lights]]\ntype = \"point\"\nposition = [0, 0, 1e19]\n"); },
                     {"scene.lights[0].position"});
    EXPECT_NO_THROW(Parse("[scene]\ncamera_position = [1e8, 0, 0]\ncamera_target = [0, 0, 0]\n"));
    // The camera a scene file brings, or the framing camera, pass the same bound.
    ExpectInputError(
        [] {
            LookAtCamera({0, 0, 5e8}, {0, 0, 0}, {0, 1, 0}, 40.0, 1.5, 0.05, "scene.gltf: camera");
        },
        {"scene.gltf: camera"});
}

TEST(Limits, InfiniteLightIntensityIsABadValue) {
    // Passed the config check (inf >= 0) and failed later naming "point 0", exit status 1.
    ExpectInputError([] { Parse("[[scene.lights]]\nintensity = inf\n"); },
                     {"scene.lights[0].intensity", "inf"});
    ExpectInputError([] { Parse("[[scene.lights]]\nintensity = 1e30\ncolor = [10, 1, 1]\n"); },
                     {"scene.lights[0].color"});
    EXPECT_NO_THROW(Parse("[[scene.lights]]\nintensity = 1e6\n"));
}

TEST(Limits, SizesThatWouldWrapAreRefused) {
    // 4294967424 = 2^32 + 128 was cast to int: a 128-pixel SLM without a word.
    ExpectInputError([] { Parse("[slm]\nwidth = 4294967424\n"); }, {"slm.width", "4294967424"});
    ExpectInputError([] { Parse("[slm]\nheight = -1\n"); }, {"slm.height"});
    // A huge z_w made the guard band a negative int and the run exit 0 with a wrong grid.
    ExpectInputError([] { Parse("[hologram]\nwrp_distance = 1e12\n"); },
                     {"hologram.wrp_distance", "guard band"});
    ExpectInputError([] { Parse("[hologram]\nwrp_distance = 10\n"); }, {"hologram.wrp_distance"});
    EXPECT_NO_THROW(Parse("[hologram]\nwrp_distance = 0.05\n"));
    // INT64_MAX points overflowed the memory estimate into a small number.
    ExpectInputError([] { Parse("[render]\npoints = 9223372036854775807\n"); }, {"render.points"});
    RunOptions most = Parse("[render]\npoints = 2147483647\n");
    ExpectInputError([&] { CheckMemory(most); }, {"render.points = 2147483647", "GiB", "bytes"});
}

TEST(Limits, UpFrontMemoryCheckNamesWhatSetsTheSize) {
    ::setenv("HOLO_MEMORY_BYTES", "1000000", 1);
    RunOptions options = Parse("[slm]\nwidth = 512\nheight = 512\n");
    ExpectInputError([&] { CheckMemoryNeed(EstimateFieldBytes(options), "slm.width x slm.height"); },
                     {"slm.width x slm.height", "bytes", "needs about"});
    ExpectInputError([&] { CheckMemoryNeed(EstimateReconstructBytes(options, 30, 2), "DIR: 30 phase maps"); },
                     {"DIR: 30 phase maps"});
    ::unsetenv("HOLO_MEMORY_BYTES");
    EXPECT_NO_THROW(CheckMemoryNeed(EstimateFieldBytes(options), "slm.width x slm.height"));
}

TEST(Limits, HugeVertexCoordinateInASceneFileNamesTheFile) {
    ScopedTempDir dir;
    testing::WriteText(dir.File("far.obj"), "v 0 0 0\nv 1 0 0\nv 0 1e19 0\nf 1 2 3\n");
#if HOLO_HAVE_ASSIMP
    ExpectInputError([&] { LoadScene(dir.File("far.obj"), LoadOptions{false}); }, {"far.obj", "vertex 2"});
#endif
}

}  // namespace
}  // namespace holo
