// holo batch end to end: a small job (the demo scene on an orbit of 3 views, a glTF animation
// of 3 frames written here, n_h = 2, 128 x 96) rendered serially and under mpirun -np 2 and 3
// gives the same bytes and the same manifest apart from timings; a killed run resumes without
// rendering its finished item again; bad job files are refused before anything is written.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <thread>

#include <fmt/format.h>

#include "holo/batch/camera_path.h"
#include "holo/batch/job.h"
#include "holo/batch/sha256.h"
#include "holo/io/test_support.h"
#include "holo/util/json.h"

namespace holo {
namespace {

namespace fs = std::filesystem;
using testing::CommandRun;
using testing::ScopedTempDir;

std::string Base64(const std::vector<uint8_t>& bytes) {
    static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t n = (uint32_t(bytes[i]) << 16) | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                           (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
        out += kDigits[(n >> 18) & 63], out += kDigits[(n >> 12) & 63];
        out += i + 1 < bytes.size() ? kDigits[(n >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? kDigits[n & 63] : '=';
    }
    return out;
}

template <typename T>
void Append(std::vector<uint8_t>& bytes, const std::vector<T>& values) {
    const auto* p = reinterpret_cast<const uint8_t*>(values.data());
    bytes.insert(bytes.end(), p, p + values.size() * sizeof(T));
}

// A glTF 2.0 file: a wall and a cube in front of it, the cube's node translated by an
// animation with keys at 0, 1/60 and 2/60 s (three video frames at 60 fps), and a camera.
void WriteAnimatedGltf(const std::string& path) {
    const std::vector<float> cube = {-0.2f, -0.2f, -0.2f, 0.2f, -0.2f, -0.2f, 0.2f, 0.2f, -0.2f, -0.2f, 0.2f, -0.2f,
                                     -0.2f, -0.2f, 0.2f,  0.2f, -0.2f, 0.2f,  0.2f, 0.2f, 0.2f,  -0.2f, 0.2f, 0.2f};
    const std::vector<uint16_t> cubeIndices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                               2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};
    const std::vector<float> wall = {-2, -2, -3, 2, -2, -3, 2, 2, -3, -2, 2, -3};
    const std::vector<uint16_t> wallIndices = {0, 1, 2, 0, 2, 3};
    const std::vector<float> times = {0.0f, 1.0f / 60.0f, 2.0f / 60.0f};
    const std::vector<float> moves = {-0.3f, 0.0f, -1.5f, 0.0f, 0.0f, -1.5f, 0.3f, 0.1f, -1.5f};
    std::vector<uint8_t> buffer;
    Append(buffer, cube);         // 0: 96 bytes
    Append(buffer, cubeIndices);  // 96: 72 bytes
    Append(buffer, wall);         // 168: 48 bytes
    Append(buffer, wallIndices);  // 216: 12 bytes
    Append(buffer, times);        // 228: 12 bytes
    Append(buffer, moves);        // 240: 36 bytes
    const std::string gltf = fmt::format(R"({{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1, 2]}}],
  "nodes": [{{"mesh": 0, "translation": [-0.3, 0.0, -1.5], "name": "cube"}}, {{"mesh": 1, "name": "wall"}},
            {{"camera": 0, "name": "eye"}}],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.7, "znear": 0.1, "aspectRatio": 1.3333}}}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}},
             {{"primitives": [{{"attributes": {{"POSITION": 2}}, "indices": 3}}]}}],
  "animations": [{{"name": "slide", "channels": [{{"sampler": 0, "target": {{"node": 0, "path": "translation"}}}}],
                   "samplers": [{{"input": 4, "output": 5, "interpolation": "LINEAR"}}]}}],
  "buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 96}}, {{"buffer": 0, "byteOffset": 96, "byteLength": 72}},
                  {{"buffer": 0, "byteOffset": 168, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 216, "byteLength": 12}},
                  {{"buffer": 0, "byteOffset": 228, "byteLength": 12}}, {{"buffer": 0, "byteOffset": 240, "byteLength": 36}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-0.2, -0.2, -0.2], "max": [0.2, 0.2, 0.2]}},
    {{"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, -2, -3], "max": [2, 2, -3]}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    {{"bufferView": 4, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [0.0334]}},
    {{"bufferView": 5, "componentType": 5126, "count": 3, "type": "VEC3"}}
  ]
}}
)",
                                         buffer.size(), Base64(buffer));
    testing::WriteText(path, gltf);
}

// The job of the issue: 2 scenes, an orbit of 3 views, an animation of 3 frames, n_h = 2.
std::string SmallJob(int subframes = 2) {
    return fmt::format(R"(
[slm]
width = 128
height = 96
[render]
points = 1500
frames = {}
[batch]
fps = 60
[batch.output]
focus = [0.006]
pinhole = ["npy"]
[[batch.scenes]]
demo = true
[batch.scenes.orbit]
center = [0.0, -0.3, -3.0]
radius = 3.0
start = -6.0
end = 6.0
count = 3
[[batch.scenes]]
name = "slide"
file = "slide.gltf"
[batch.scenes.animation]
name = "slide"
frames = 3
)",
                       subframes);
}

// A folder's files (relative path -> bytes), the manifest apart.
std::map<std::string, std::vector<uint8_t>> FolderFiles(const fs::path& root) {
    std::map<std::string, std::vector<uint8_t>> files;
    for (const auto& entry : fs::recursive_directory_iterator(root))
        if (entry.is_regular_file() && entry.path().filename() != "manifest.json")
            files[fs::relative(entry.path(), root).string()] = testing::ReadBytes(entry.path().string());
    return files;
}

// manifest.json with the run's timings and workers taken out: what must match between runs.
std::string ManifestWithoutTimings(const fs::path& root) {
    Json doc = Json::Parse(testing::ReadText((root / "manifest.json").string()), "manifest.json");
    Json out = Json::MakeObject();
    for (const char* key : {"format", "version", "job", "items_total", "items_complete"}) out[key] = *doc.Find(key);
    Json items = Json::MakeArray();
    for (const Json& entry : doc.Find("items")->Items()) {
        Json e = Json::MakeObject();
        for (const char* key : {"index", "name", "inputs", "files"}) e[key] = *entry.Find(key);
        items.Push(e);
    }
    out["items"] = items;
    return out.Dump();
}

class BatchRun : public ::testing::Test {
  protected:
    void SetUp() override {
        WriteAnimatedGltf(dir_.File("slide.gltf"));
        testing::WriteText(dir_.File("job.toml"), SmallJob());
    }
    CommandRun Batch(const std::string& out, const std::string& prefix = "") {
        return testing::RunCommand(fmt::format("{} timeout 300 {} batch {} --out {}", prefix, HOLO_BINARY,
                                               dir_.File("job.toml"), dir_.File(out)));
    }
    ScopedTempDir dir_;
};

// How the tests start mpirun: as root it needs OpenMPI's two confirmations, on a small machine
// --oversubscribe, and no core binding so that three ranks share two cores. Under
// AddressSanitizer the ranks run without leak detection: OpenMPI's runtime (libmpi, hwloc,
// PMIx) keeps allocations to exit that no API frees, through frames the unwinder cannot name
// for a suppression; the serial runs keep holo's own leak checks.
std::string MpiRun(int ranks) {
#if defined(__SANITIZE_ADDRESS__)
    const char* sanitizer = "ASAN_OPTIONS=detect_leaks=0 ";
#else
    const char* sanitizer = "";
#endif
    return fmt::format("{}OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader "
                       "OMPI_MCA_btl_vader_single_copy_mechanism=none mpirun --oversubscribe --bind-to none -np {}",
                       sanitizer, ranks);
}

std::string MpiSkipReason() {
#if !HOLO_MPI
    return "this holo was built without MPI (HOLO_MPI=OFF, no libopenmpi-dev): the MPI batch tests do not run";
#else
    if (testing::RunCommand("command -v mpirun").status != 0) return "mpirun is absent: the MPI batch tests do not run";
    return "";
#endif
}

TEST_F(BatchRun, SerialRunWritesEveryItemAndItsManifest) {
    CommandRun run = Batch("serial");
    ASSERT_EQ(run.status, 0) << run.out;
    const fs::path root = dir_.Path() / "serial";
    for (const char* item : {"demo_0000", "demo_0001", "demo_0002", "slide_0000", "slide_0001", "slide_0002"}) {
        for (const char* file : {"phase_r_000.png", "phase_b_001.png", "phase_rgb_001.png", "channel_power.json",
                                 "holo.toml", "reconstruction_z6.000mm.png", "pinhole_rgb.npy", "pinhole_depth.npy"})
            EXPECT_TRUE(fs::is_regular_file(root / item / file)) << item << "/" << file;
    }
    Json manifest = Json::Parse(testing::ReadText((root / "manifest.json").string()), "manifest.json");
    ASSERT_EQ(manifest.Find("items")->Items().size(), 6u);
    // Every listed digest is the file's (an independent hash of the bytes on disk).
    for (const Json& entry : manifest.Find("items")->Items())
        for (const Json& file : entry.Find("files")->Items()) {
            const fs::path path = root / entry.Find("name")->AsString() / file.Find("name")->AsString();
            EXPECT_EQ(Sha256Hex(testing::ReadBytes(path.string())), file.Find("sha256")->AsString()) << path;
        }
    // The animation moves the cube: its frames differ; no hidden staging folder is left.
    EXPECT_NE(testing::ReadBytes((root / "slide_0000" / "pinhole_depth.npy").string()),
              testing::ReadBytes((root / "slide_0002" / "pinhole_depth.npy").string()));
    for (const auto& entry : fs::directory_iterator(root))
        EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
    // A rerun finds everything complete and renders nothing.
    CommandRun again = Batch("serial");
    ASSERT_EQ(again.status, 0) << again.out;
    EXPECT_NE(again.out.find("0 item(s) rendered, 6 already complete"), std::string::npos) << again.out;
}

TEST_F(BatchRun, MpiRunsMatchTheSerialRunByteForByte) {
    if (std::string reason = MpiSkipReason(); !reason.empty()) GTEST_SKIP() << reason;
    CommandRun serial = Batch("serial");
    ASSERT_EQ(serial.status, 0) << serial.out;
    const auto expected = FolderFiles(dir_.Path() / "serial");
    const std::string manifest = ManifestWithoutTimings(dir_.Path() / "serial");
    for (int ranks : {2, 3}) {
        const std::string out = fmt::format("mpi{}", ranks);
        CommandRun run = Batch(out, MpiRun(ranks));
        ASSERT_EQ(run.status, 0) << run.out;
        const auto files = FolderFiles(dir_.Path() / out);
        ASSERT_EQ(files.size(), expected.size()) << ranks << " ranks";
        for (const auto& [name, bytes] : expected) {
            auto found = files.find(name);
            ASSERT_NE(found, files.end()) << name << " missing with " << ranks << " ranks";
            EXPECT_TRUE(found->second == bytes) << name << " differs with " << ranks << " ranks";
        }
        EXPECT_EQ(ManifestWithoutTimings(dir_.Path() / out), manifest) << ranks << " ranks";
        // Rank 0 handed items to the others too.
        const std::string text = testing::ReadText((dir_.Path() / out / "manifest.json").string());
        EXPECT_NE(text.find("\"worker\": \"rank 1\""), std::string::npos) << text.substr(0, 400);
    }
}

TEST_F(BatchRun, KilledRunResumesWithoutRenderingItsFinishedItemAgain) {
    // Longer items (n_h = 8), so that the kill lands between the first item and the last.
    testing::WriteText(dir_.File("job.toml"), SmallJob(8));
    const fs::path root = dir_.Path() / "resume";
    const std::string command = fmt::format("{} batch {} --out {} --threads 1 >/dev/null 2>&1 & echo $!", HOLO_BINARY,
                                            dir_.File("job.toml"), root.string());
    CommandRun started = testing::RunCommand(command);
    const long pid = std::atol(started.out.c_str());
    ASSERT_GT(pid, 0) << started.out;
    const fs::path journal = root / ".manifest-journal";
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (std::chrono::steady_clock::now() < deadline) {
        if (fs::exists(journal) && testing::ReadText(journal.string()).find('\n') != std::string::npos) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    testing::RunCommand(fmt::format("kill -9 {}", pid));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_TRUE(fs::exists(root / "demo_0000" / "phase_r_007.png"));
    EXPECT_FALSE(fs::exists(root / "manifest.json")) << "the run finished before the kill; the test proves nothing";
    struct stat before{};
    ASSERT_EQ(::stat((root / "demo_0000" / "phase_r_000.png").c_str(), &before), 0);

    CommandRun rerun = Batch("resume");
    ASSERT_EQ(rerun.status, 0) << rerun.out;
    EXPECT_EQ(rerun.out.find("demo_0000 "), std::string::npos) << "the first item was rendered again:\n" << rerun.out;
    struct stat after{};
    ASSERT_EQ(::stat((root / "demo_0000" / "phase_r_000.png").c_str(), &after), 0);
    EXPECT_EQ(before.st_ino, after.st_ino);
    EXPECT_EQ(before.st_mtim.tv_nsec, after.st_mtim.tv_nsec);
    Json manifest = Json::Parse(testing::ReadText((root / "manifest.json").string()), "manifest.json");
    EXPECT_EQ(manifest.Find("items")->Items().size(), 6u);
    for (const auto& entry : fs::directory_iterator(root))
        EXPECT_NE(entry.path().filename().string().find(".partial-"), 0u) << entry.path();
}

TEST_F(BatchRun, BadJobsAreRefusedBeforeAnythingIsWritten) {
    struct Case {
        std::string edit, from, to, expect;
    };
    const std::vector<Case> cases = {
        {"unknown key", "fps = 60", "fps = 60\nfsp = 1", "batch.fsp"},
        {"unknown scene key", "radius = 3.0", "radius = 3.0\nradios = 1", "batch.scenes[0].orbit.radios"},
        {"missing scene", "file = \"slide.gltf\"", "file = \"nowhere.gltf\"", "nowhere.gltf"},
        {"empty camera path", "[batch.scenes.animation]\nname = \"slide\"\nframes = 3",
         "[batch.scenes.path]\nkeys = []", "camera path is empty"},
        {"unknown config key", "points = 1500", "points = 1500\npionts = 3", "render.pionts"},
        {"frames disagree", "frames = 3\n", "frames = 3\n[batch.scenes.orbit]\ncenter = [0, 0, 0]\nradius = 1\ncount = 4\n",
         "orbit.count"},
    };
    for (const Case& c : cases) {
        std::string job = SmallJob();
        const std::size_t at = job.find(c.from);
        ASSERT_NE(at, std::string::npos) << c.edit;
        job.replace(at, c.from.size(), c.to);
        testing::WriteText(dir_.File("job.toml"), job);
        CommandRun run = Batch("never");
        EXPECT_EQ(run.status, 2) << c.edit << ": " << run.out;
        EXPECT_NE(run.out.find(c.expect), std::string::npos) << c.edit << ": " << run.out;
        EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << c.edit << ": " << run.out;
        EXPECT_FALSE(fs::exists(dir_.Path() / "never")) << c.edit;
    }
}

TEST(BatchJob, ExpandsScenesIntoNamedSeededItems) {
    ScopedTempDir dir;
    WriteAnimatedGltf(dir.File("slide.gltf"));
    testing::WriteText(dir.File("job.toml"), SmallJob());
    const BatchJob job = LoadBatchJob(dir.File("job.toml"));
    ASSERT_EQ(job.items.size(), 6u);
    EXPECT_EQ(job.items[0].name, "demo_0000");
    EXPECT_EQ(job.items[5].name, "slide_0002");
    EXPECT_EQ(job.items[4].animation, 0);
    EXPECT_DOUBLE_EQ(job.items[4].time, 1.0 / 60.0);
    EXPECT_EQ(job.items[2].options.render.frames, 2);
    // Seeds from the item's name: stable, distinct, and independent of the item's position.
    EXPECT_EQ(job.items[1].options.render.seed, ItemSeed(1, "demo_0001"));
    EXPECT_NE(job.items[1].options.render.seed, job.items[2].options.render.seed);
    EXPECT_LT(job.items[1].options.render.seed, uint64_t(1) << 62);
    // The orbit's end is exclusive: views at -6, -2 and 2 degrees, radius 3 around (0, -0.3, -3).
    ASSERT_TRUE(job.items[1].camera);
    const double degree = 3.14159265358979323846 / 180.0;
    for (int k = 0; k < 3; ++k) {
        const double azimuth = (-6.0 + 4.0 * k) * degree;
        EXPECT_NEAR(job.items[k].camera->position.x, 3.0 * std::sin(azimuth), 1e-12) << k;
        EXPECT_NEAR(job.items[k].camera->position.z, -3.0 + 3.0 * std::cos(azimuth), 1e-12) << k;
        EXPECT_NEAR(job.items[k].camera->target.z, -3.0, 1e-12) << k;
    }
}

TEST(CameraPath, InterpolatesKeysAndHoldsTheEnds) {
    std::vector<CameraKey> keys(3);
    for (int k = 0; k < 3; ++k) {
        keys[k].time = k;
        keys[k].position = Vec3(double(k * k), 0, 0);
        keys[k].target = Vec3(0, 0, -1);
    }
    EXPECT_DOUBLE_EQ(SampleCameraPath(keys, PathInterpolation::Linear, 1.5).position.x, 2.5);
    EXPECT_DOUBLE_EQ(SampleCameraPath(keys, PathInterpolation::Linear, -1).position.x, 0.0);
    EXPECT_DOUBLE_EQ(SampleCameraPath(keys, PathInterpolation::Linear, 9).position.x, 4.0);
    // Catmull-Rom passes through the keys and, on x = t^2 with the ends repeated, gives
    // 0.5 (2 p1 + t (p2 - p0) + t^2 (2 p0 - 5 p1 + 4 p2 - p3) + t^3 (3 p1 - p0 - 3 p2 + p3)).
    EXPECT_DOUBLE_EQ(SampleCameraPath(keys, PathInterpolation::CatmullRom, 1.0).position.x, 1.0);
    const double t = 0.5, p0 = 0, p1 = 1, p2 = 4, p3 = 4;
    const double expected = 0.5 * (2 * p1 + t * (p2 - p0) + t * t * (2 * p0 - 5 * p1 + 4 * p2 - p3) +
                                   t * t * t * (3 * p1 - p0 - 3 * p2 + p3));
    EXPECT_NEAR(SampleCameraPath(keys, PathInterpolation::CatmullRom, 1.5).position.x, expected, 1e-12);
}

}  // namespace
}  // namespace holo
