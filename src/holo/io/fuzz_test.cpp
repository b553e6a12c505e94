// A deterministic mutation fuzzer over every parser that takes a user's file or text (g++ has
// no libFuzzer). Each format starts from valid seed inputs; every round applies a few seeded
// mutations (bit flips, random and "interesting" bytes, truncations, deleted and duplicated
// chunks, numbers at the edges of int, float and the project's limits) and runs the parser
// in-process. The parser must accept the input or throw InputError: any other exception fails
// the test, a crash or a run past the time limit ends the process after saving the input.
//
// The default, 1000 inputs per format (about 10 s in all, a minute under ASan), keeps CI short. Longer runs:
//   HOLO_FUZZ_ITERATIONS=20000 HOLO_FUZZ_SEED=7 build/release/holo_tests --gtest_filter='Fuzz.*'
// HOLO_FUZZ_TIME_LIMIT_S (default 10) bounds each input; saved inputs go to HOLO_FUZZ_OUT
// (default: the system temporary folder) as fuzz-<format>-<round>.bin.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include "holo/core/options.h"
#include "holo/encode/lut.h"
#include "holo/io/exr.h"
#include "holo/io/hologram_ply.h"
#include "holo/io/npy.h"
#include "holo/io/ply.h"
#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/scene/load.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<uint8_t>;

int EnvInt(const char* name, int fallback) {
    const char* text = std::getenv(name);
    return text && *text ? std::max(1, std::atoi(text)) : fallback;
}

// The input under test, for the crash and hang reports (written with async-signal-safe calls).
char gReportPath[4096];
std::atomic<const uint8_t*> gInput{nullptr};
std::atomic<std::size_t> gInputSize{0};

void SaveInput() {
    const uint8_t* data = gInput.load();
    if (!data) return;
    int fd = ::open(gReportPath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    std::size_t size = gInputSize.load(), done = 0;
    while (done < size) {
        ssize_t n = ::write(fd, data + done, size - done);
        if (n <= 0) break;
        done += std::size_t(n);
    }
    ::close(fd);
    const char note[] = "\nholo fuzz: crashed; the input is saved at ";
    (void)!::write(2, note, sizeof note - 1);
    (void)!::write(2, gReportPath, std::strlen(gReportPath));
    (void)!::write(2, "\n", 1);
}

void OnCrash(int signal) {
    SaveInput();
    ::signal(signal, SIG_DFL);
    ::raise(signal);
}

class Mutator {
  public:
    explicit Mutator(uint64_t seed) : lcg_(seed) {}

    std::size_t Pick(std::size_t n) { return n ? std::size_t(lcg_.Next() >> 33) % n : 0; }

    Bytes Mutate(const Bytes& original) {
        Bytes bytes = original;
        static const char* kNumbers[] = {"0",
                                         "-1",
                                         "1e19",
                                         "-1e19",
                                         "2e18",
                                         "1e308",
                                         "nan",
                                         "inf",
                                         "-inf",
                                         "4294967296",
                                         "4294967424",
                                         "2147483648",
                                         "9223372036854775807",
                                         "1e-320",
                                         "65536",
                                         "100000001",
                                         "0.0",
                                         "1e8"};
        static const uint8_t kBytes[] = {0,   '\n', '\r', ' ', '"', '[', ']',
                                         '{', '}',  ',',  '=', '.', '-', 0xff};
        const int edits = 1 + int(Pick(4));
        for (int e = 0; e < edits; ++e) {
            std::size_t at = Pick(bytes.size() + 1);
            switch (Pick(9)) {
                case 0:
                    if (!bytes.empty()) bytes[Pick(bytes.size())] ^= uint8_t(1u << Pick(8));
                    break;
                case 1:
                    if (!bytes.empty()) bytes[Pick(bytes.size())] = uint8_t(lcg_.Next() >> 56);
                    break;
                case 2:
                    bytes.resize(Pick(bytes.size() + 1));
                    break;
                case 3:
                    bytes.insert(bytes.begin() + std::ptrdiff_t(at), kBytes[Pick(sizeof kBytes)]);
                    break;
                case 4: {  // a number over a run of digits (or anywhere)
                    std::string number = kNumbers[Pick(std::size(kNumbers))];
                    std::size_t end = at;
                    while (end < bytes.size() &&
                           (std::isdigit(bytes[end]) || bytes[end] == '.' || bytes[end] == 'e'))
                        ++end;
                    bytes.erase(bytes.begin() + std::ptrdiff_t(at), bytes.begin() + std::ptrdiff_t(end));
                    bytes.insert(bytes.begin() + std::ptrdiff_t(at), number.begin(), number.end());
                    break;
                }
                case 5: {  // a large binary word (sizes, counts, offsets)
                    const uint32_t big[] = {0xffffffffu, 0x7fffffffu, 0x80000000u, 0x10000000u, 0x5f5e1010u};
                    uint32_t v = big[Pick(std::size(big))];
                    for (int b = 0; b < 4 && at + b < bytes.size(); ++b)
                        bytes[at + b] = uint8_t(v >> (8 * b));
                    break;
                }
                case 6: {  // delete a chunk
                    std::size_t n = std::min(bytes.size() - std::min(at, bytes.size()), 1 + Pick(32));
                    bytes.erase(bytes.begin() + std::ptrdiff_t(at), bytes.begin() + std::ptrdiff_t(at + n));
                    break;
                }
                case 7: {  // duplicate a chunk (repeated lines, elements, chunks)
                    if (bytes.empty()) break;
                    std::size_t from = Pick(bytes.size()), n = std::min(bytes.size() - from, 1 + Pick(64));
                    Bytes chunk(bytes.begin() + std::ptrdiff_t(from),
                                bytes.begin() + std::ptrdiff_t(from + n));
                    bytes.insert(bytes.begin() + std::ptrdiff_t(std::min(at, bytes.size())), chunk.begin(),
                                 chunk.end());
                    break;
                }
                case 8:  // flip a byte's case or sign, for keywords
                    if (!bytes.empty()) bytes[Pick(bytes.size())] ^= 0x20;
                    break;
            }
        }
        return bytes;
    }

  private:
    testing::Lcg lcg_;
};

Bytes FromText(const std::string& text) { return Bytes(text.begin(), text.end()); }

// Runs `parse` on `rounds` mutations of each seed; `parse` gets the path of a file holding the
// input (named with `extension`) and the bytes themselves.
void Fuzz(const std::string& format, const std::string& extension, const std::vector<Bytes>& seeds,
          const std::function<void(const std::string& path, const Bytes& bytes)>& parse) {
    const int rounds = EnvInt("HOLO_FUZZ_ITERATIONS", 1000);
    const int limitSeconds = EnvInt("HOLO_FUZZ_TIME_LIMIT_S", 10);
    const uint64_t seed = uint64_t(EnvInt("HOLO_FUZZ_SEED", 1));
    const char* outDir = std::getenv("HOLO_FUZZ_OUT");
    fs::path reports = outDir && *outDir ? fs::path(outDir) : fs::temp_directory_path();
    testing::ScopedTempDir dir;
    const std::string path = dir.File("input" + extension);
    Mutator mutator(seed * 0x9e3779b97f4a7c15ull ^ std::hash<std::string>{}(format));

    struct sigaction action {
    }, old[4];
    action.sa_handler = OnCrash;
    sigemptyset(&action.sa_mask);
    const int signals[4] = {SIGSEGV, SIGABRT, SIGBUS, SIGFPE};
    for (int k = 0; k < 4; ++k) ::sigaction(signals[k], &action, &old[k]);

    // The watchdog: a parser that runs past the limit is a hang; save its input and stop.
    std::atomic<int64_t> deadline{0};
    std::atomic<bool> done{false};
    std::thread watchdog([&] {
        while (!done.load()) {
            int64_t d = deadline.load();
            int64_t now = std::chrono::steady_clock::now().time_since_epoch().count();
            if (d != 0 && now > d) {
                SaveInput();
                std::fprintf(stderr, "holo fuzz: %s ran past %d s on one input\n", format.c_str(),
                             limitSeconds);
                std::_Exit(3);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    });

    int accepted = 0, rejected = 0, other = 0;
    auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < rounds; ++r) {
        const Bytes input =
            r < int(seeds.size()) ? seeds[std::size_t(r)] : mutator.Mutate(seeds[mutator.Pick(seeds.size())]);
        testing::WriteBytes(path, input);
        std::snprintf(gReportPath, sizeof gReportPath, "%s/fuzz-%s-%d.bin", reports.c_str(), format.c_str(),
                      r);
        gInputSize = input.size();
        gInput = input.data();
        deadline = (std::chrono::steady_clock::now() + std::chrono::seconds(limitSeconds))
                       .time_since_epoch()
                       .count();
        try {
            parse(path, input);
            ++accepted;
        } catch (const InputError&) {
            ++rejected;
        } catch (const std::exception& e) {
            ++other;
            SaveInput();
            ADD_FAILURE() << format << " round " << r << ": not an InputError: " << e.what()
                          << " (input saved at " << gReportPath << ")";
        }
        deadline = 0;
        gInput = nullptr;
        if (r < int(seeds.size())) {
            EXPECT_EQ(accepted, r + 1) << format << ": seed " << r << " is not valid";
        }
    }
    done = true;
    watchdog.join();
    for (int k = 0; k < 4; ++k) ::sigaction(signals[k], &old[k], nullptr);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("[ fuzz ] %-12s %5d inputs: %5d accepted, %5d InputError, %d other; %.0f inputs/s\n",
                format.c_str(), rounds, accepted, rejected, other, rounds / std::max(seconds, 1e-9));
}

const std::string kMeshPly =
    "ply\nformat ascii 1.0\ncomment a quad\nelement vertex 4\nproperty float x\nproperty float y\nproperty "
    "float z\n"
    "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 "
    "2\n3 0 2 3\n";

Bytes BinaryMeshPly() {
    std::string header =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
    Bytes bytes = FromText(header);
    const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint8_t* p = reinterpret_cast<const uint8_t*>(v);
    bytes.insert(bytes.end(), p, p + sizeof v);
    bytes.push_back(3);
    const uint32_t f[3] = {0, 1, 2};
    p = reinterpret_cast<const uint8_t*>(f);
    bytes.insert(bytes.end(), p, p + sizeof f);
    return bytes;
}

std::string HologramPly(PlyFormat format) {
    testing::ScopedTempDir dir;
    HologramPoints points;
    for (int k = 0; k < 5; ++k)
        points.push_back(1e-5 * k, -2e-5 * k, 1e-3 * k, 1.0f, 0.25f * k, uint8_t(k % 3));
    WriteHologramPly(dir.File("h.ply"), points, 0.01, format);
    return testing::ReadText(dir.File("h.ply"));
}

const std::string kObj =
    "# a quad\no quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "vn 0 0 1\ns off\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";

// A glTF quad with its buffer inline (base64), a camera and a point light.
const std::string kGltf =
    R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],)"
    R"("nodes":[{"mesh":0,"translation":[0,0,-1]},{"camera":0,"translation":[0,0,3]}],)"
    R"("cameras":[{"type":"perspective","perspective":{"yfov":0.6,"znear":0.1,"aspectRatio":1.5}}],)"
    R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],)"
    R"("materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1]}}],)"
    R"("buffers":[{"byteLength":60,"uri":"data:application/octet-stream;base64,)"
    R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAABAAIAAAACAAMA"}],)"
    R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":12}],)"
    R"("accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)"
    R"({"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}]})";

const std::string kToml = R"(# a run
[slm]
width = 96
height = 64
pitch = 4.5e-6
wavelengths = [638e-9, 520e-9, 450e-9]

[hologram]
wrp_distance = 0.002
d_min = 0.0
d_max = 0.002
trig = "fast"

[render]
points = 3000
frames = 2
scatter = "viewports:3"
gaze = [0.1, -0.2]

[scene]
camera_position = [0, 0.5, 3]
camera_target = [0, 0, 0]
fov_y = 40

[[scene.lights]]
type = "point"
position = [1, 2, 3]
color = [1, 0.9, 0.8]
intensity = 10
)";

void ParseToml(const Bytes& bytes) {
    Config config = Config::FromString(
        std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "fuzz.toml");
    ParseRunOptions(config);
    config.CheckAllRead();
}

TEST(Fuzz, PlyPoints) {
    Fuzz("ply-points", ".ply",
         {FromText(kMeshPly), BinaryMeshPly(), FromText(HologramPly(PlyFormat::BinaryBigEndian))},
         [](const std::string& path, const Bytes&) {
             ReadPlyElement(path);
             for (const PlyElement& element : ReadPlyHeader(path).elements)
                 if (element.name == "face") ReadPlyElement(path, "face");
         });
}

TEST(Fuzz, HologramPly) {
    Fuzz("hologram-ply", ".ply",
         {FromText(HologramPly(PlyFormat::BinaryLittleEndian)), FromText(HologramPly(PlyFormat::Ascii))},
         [](const std::string& path, const Bytes&) { ReadHologramPly(path, 0.01); });
}

#if HOLO_HAVE_ASSIMP
TEST(Fuzz, PlyScene) {
    Fuzz("ply-scene", ".ply", {FromText(kMeshPly), BinaryMeshPly()},
         [](const std::string& path, const Bytes&) { LoadScene(path, LoadOptions{false}); });
}

TEST(Fuzz, ObjScene) {
    Fuzz("obj-scene", ".obj", {FromText(kObj)},
         [](const std::string& path, const Bytes&) { LoadScene(path, LoadOptions{false}); });
}

TEST(Fuzz, GltfScene) {
    Fuzz("gltf-scene", ".gltf", {FromText(kGltf)},
         [](const std::string& path, const Bytes&) { LoadScene(path, LoadOptions{false}); });
}
#endif

TEST(Fuzz, TomlConfig) {
    Fuzz("toml", ".toml", {FromText(kToml)},
         [](const std::string&, const Bytes& bytes) { ParseToml(bytes); });
}

TEST(Fuzz, SetOverrides) {
    const std::vector<Bytes> seeds = {FromText("slm.width=96"),
                                      FromText("hologram.wrp_distance=0.002"),
                                      FromText("scene.camera_position=[0,0.5,3]"),
                                      FromText("render.scatter=\"viewports:4\""),
                                      FromText("encode.lut=[\"\",\"\",\"\"]"),
                                      FromText("render.points=1e5")};
    Fuzz("set", ".txt", seeds, [](const std::string&, const Bytes& bytes) {
        Config config;
        config.Set(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        ParseRunOptions(config);
        config.CheckAllRead();
    });
}

TEST(Fuzz, Lut) {
    testing::ScopedTempDir dir;
    WriteLutFile(dir.File("a.lut"), Lut::Linear());
    Bytes twoColumns = testing::ReadBytes(dir.File("a.lut"));
    std::string oneColumn;
    for (int g = 0; g < 256; ++g) oneColumn += fmt::format("{:.6f}\n", 2 * M_PI * g / 256.0);
    Fuzz("lut", ".lut", {twoColumns, FromText(oneColumn)},
         [](const std::string& path, const Bytes&) { Lut::FromFile(path); });
}

TEST(Fuzz, NpyPngExr) {
    testing::ScopedTempDir dir;
    ComplexPlane field(5, 4);
    WriteNpy(dir.File("a.npy"), field);
    Fuzz("npy", ".npy", {testing::ReadBytes(dir.File("a.npy"))},
         [](const std::string& path, const Bytes&) { ReadNpy(path); });
    Image image(9, 7, 3, 8);
    for (std::size_t k = 0; k < image.data8.size(); ++k) image.data8[k] = uint8_t(k * 37);
    WritePng(dir.File("a.png"), image);
    Fuzz("png", ".png", {testing::ReadBytes(dir.File("a.png"))},
         [](const std::string& path, const Bytes&) { ReadPng(path); });
    RealPlane plane(17, 18);
    WriteExrRgb(dir.File("a.exr"), plane, plane, plane,
                {.pixelType = ExrPixelType::Half, .compression = ExrCompression::Zip});
    Fuzz("exr", ".exr", {testing::ReadBytes(dir.File("a.exr"))},
         [](const std::string& path, const Bytes&) { ReadExr(path); });
}

}  // namespace
}  // namespace holo
