// Issue 16: the checks in front of assimp and libpng, for what they hang, crash or allocate on:
// a PLY header that never ends, a NUL byte, counts beyond the file, a texture whose header
// claims gigabytes. Each is refused quickly with a message naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "holo/io/ply.h"
#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/scene/load.h"
#include "holo/scene/png_texture.h"
#include "holo/util/error.h"

#include <fmt/format.h>

namespace holo {
namespace {

namespace fs = std::filesystem;
using testing::ExpectInputError;
using testing::ScopedTempDir;

// The PLY guard in front of assimp: each of these hung or crashed it, or cost memory in
// proportion to the header's claim.
TEST(Limits, PlySceneGuardRefusesWhatAssimpMishandles) {
    ScopedTempDir dir;
    auto start = std::chrono::steady_clock::now();
    testing::WriteText(dir.File("h.ply"), "ply\nformat ascii 1.0\n");  // never ends: assimp hung
    ExpectInputError([&] { CheckPlyForImport(dir.File("h.ply")); }, {"h.ply", "end_header"});
    std::string nul = "ply\nformat ascii 1.0\n";
    nul.push_back('\0');  // assimp segfaulted
    testing::WriteText(dir.File("n.ply"), nul);
    ExpectInputError([&] { CheckPlyForImport(dir.File("n.ply")); }, {"n.ply"});
    std::string body =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    testing::WriteText(dir.File("ok.ply"), body);
    EXPECT_NO_THROW(CheckPlyForImport(dir.File("ok.ply")));
    std::string nulBody = body;
    nulBody[nulBody.size() - 3] = '\0';
    testing::WriteText(dir.File("nb.ply"), nulBody);
    ExpectInputError([&] { CheckPlyForImport(dir.File("nb.ply")); }, {"nb.ply", "NUL"});
    std::string claim = body;
    claim.replace(claim.find("vertex 3"), 8, "vertex 4000000000");
    testing::WriteText(dir.File("c.ply"), claim);
    ExpectInputError([&] { CheckPlyForImport(dir.File("c.ply")); }, {"c.ply", "'vertex'", "4000000000"});
    std::string binary =
        "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nend_header\n";
    binary += std::string(399, 'x');  // 100 floats need 400 bytes
    testing::WriteText(dir.File("b.ply"), binary);
    ExpectInputError([&] { CheckPlyForImport(dir.File("b.ply")); }, {"b.ply", "'vertex'"});
    // Found by the fuzzer: a face list claiming 2147483648 indices (for a uchar count) made
    // assimp run for minutes.
    std::string longList = body;
    longList.replace(longList.find("3 0 1 2"), 7, "2147483648 0 2 3");
    testing::WriteText(dir.File("l.ply"), longList);
    ExpectInputError([&] { CheckPlyForImport(dir.File("l.ply")); }, {"l.ply", "'face'"});
    EXPECT_NO_THROW(CheckPlyForImport(DemoAssetsDirectory() + "/bunny.ply"));
#if HOLO_HAVE_ASSIMP
    // Through the scene loader, also when the extension does not say PLY.
    ExpectInputError([&] { LoadScene(dir.File("h.ply"), LoadOptions{false}); }, {"h.ply"});
    testing::WriteText(dir.File("h.mesh"), "ply\nformat ascii 1.0\n");
    ExpectInputError([&] { LoadScene(dir.File("h.mesh"), LoadOptions{false}); }, {"h.mesh"});
    ExpectInputError([&] { LoadScene("/dev/zero", LoadOptions{false}); }, {"/dev/zero", "regular"});
    // A short ".gltf" file that the glTF readers refuse: assimp then tried its other readers on
    // the bytes, one of which read past the end (a heap overflow under ASan, found by
    // fuzz/scene.cpp; kept in fuzz/corpus/scene_gltf). Only the extension's readers see it now.
    const std::string shortFile = "irrmesmd5indexarray\x84\x10;{\"as";
    testing::WriteBytes(dir.File("short.gltf"), std::vector<uint8_t>(shortFile.begin(), shortFile.end()));
    ExpectInputError([&] { LoadScene(dir.File("short.gltf"), LoadOptions{false}); }, {"short.gltf"});
#endif
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
}

uint32_t Crc32(const uint8_t* data, std::size_t size) {
    uint32_t crc = 0xffffffffu;
    for (std::size_t i = 0; i < size; ++i) {
        crc ^= data[i];
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

void PutBigEndian(std::vector<uint8_t>& bytes, std::size_t at, uint32_t value) {
    for (int b = 0; b < 4; ++b) bytes[at + b] = uint8_t(value >> (24 - 8 * b));
}

TEST(Limits, PngTextureDeclaringFarMorePixelsThanItsSizeIsRefusedBeforeDecoding) {
    ScopedTempDir dir;
    Image tiny(2, 2, 3, 8);
    WritePng(dir.File("tiny.png"), tiny);
    std::vector<uint8_t> bytes = testing::ReadBytes(dir.File("tiny.png"));
    // IHDR's width and height at offsets 16 and 20, its CRC (over type and data) at 29.
    PutBigEndian(bytes, 16, 37837);
    PutBigEndian(bytes, 20, 37837);
    PutBigEndian(bytes, 29, Crc32(bytes.data() + 12, 17));
    testing::WriteBytes(dir.File("huge.png"), bytes);
    ASSERT_LT(bytes.size(), 200u);
    Texture texture;
    std::string error;
    EXPECT_FALSE(DecodePngFile(dir.File("huge.png"), texture, error));
    EXPECT_NE(error.find("37837 x 37837"), std::string::npos) << error;
    EXPECT_TRUE(texture.srgb.empty());  // nothing allocated for the claim
    EXPECT_FALSE(DecodePngMemory(bytes.data(), bytes.size(), texture, error));
    EXPECT_TRUE(DecodePngFile(dir.File("tiny.png"), texture, error)) << error;
}

// The guard around the import itself, through the executable (the library leaves signals
// alone): a crash inside the importer, or an import past its time limit, ends holo with one
// line naming the file and exit status 2, and no output file. The faults are simulated
// ($HOLO_TEST_IMPORT_FAULT): no file is known to crash or hang assimp behind the checks above.
TEST(ImportGuard, CrashOrHangInTheImporterIsOneLineAndExitTwo) {
    ScopedTempDir dir;
    const fs::path scene = dir.Path() / "box.obj";
    testing::WriteText(scene.string(), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const fs::path out = dir.Path() / "points.ply";
    const std::string command = fmt::format("points --scene {} --points 100 --out {}", scene.string(), out.string());
    {
        const testing::CommandRun run = testing::RunCommand("HOLO_TEST_IMPORT_FAULT=crash " +
                                                            std::string(HOLO_BINARY) + " " + command);
        EXPECT_EQ(run.status, 2) << run.out;
        EXPECT_NE(run.out.find(scene.string() + ": the scene importer crashed"), std::string::npos) << run.out;
        EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    }
    {
        const auto start = std::chrono::steady_clock::now();
        const testing::CommandRun run = testing::RunCommand("HOLO_TEST_IMPORT_FAULT=hang HOLO_IMPORT_SECONDS=1 " +
                                                            std::string(HOLO_BINARY) + " " + command);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        EXPECT_EQ(run.status, 2) << run.out;
        EXPECT_NE(run.out.find("did not finish within 1 s"), std::string::npos) << run.out;
        EXPECT_LT(seconds, 30.0);
    }
    EXPECT_FALSE(fs::exists(out));
    // Without a fault the same import runs (the guard is restored after it).
    const testing::CommandRun run = testing::RunHolo(command);
    EXPECT_EQ(run.status, 0) << run.out;
    EXPECT_TRUE(fs::exists(out));
}

}  // namespace
}  // namespace holo
