// The holo executable as users run it: every bad-input path ends with a one-line message
// naming the file, key or value, exit status 2, and no output file; and the good paths write
// what the command-line contract promises.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "holo/core/points.h"
#include "holo/io/hologram_ply.h"
#include "holo/io/npy.h"
#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/util/json.h"

namespace holo {
namespace {

namespace fs = std::filesystem;
using holo::testing::ScopedTempDir;
using holo::testing::WriteText;

using holo::testing::CommandRun;

CommandRun Holo(const std::string& arguments) { return holo::testing::RunHolo(arguments); }

// A small SLM keeps each run fast.
const std::string kSmall = "--set slm.width=96 --set slm.height=64 --set hologram.wrp_distance=0.002 "
                           "--set hologram.d_max=0.002";

void ExpectBadInput(const std::string& arguments, const std::string& mustName) {
    SCOPED_TRACE(arguments);
    CommandRun run = Holo(arguments);
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find(mustName), std::string::npos) << run.out;
    // One line: the message and its newline.
    ASSERT_FALSE(run.out.empty());
    EXPECT_EQ(run.out.find('\n'), run.out.size() - 1) << run.out;
}

void WriteOnePointPly(const std::string& path, double x, double y, double z) {
    HologramPoints points;
    points.push_back(x, y, 0.002 - z, 1.0f, 0.0f, 1);
    WriteHologramPly(path, points, 0.002);
}

TEST(Cli, BadConfigurationInput) {
    ScopedTempDir dir;
    std::string out = dir.File("f.npy");
    ExpectBadInput("info /nonexistent/run.toml", "/nonexistent/run.toml");
    WriteText(dir.File("broken.toml"), "[slm\nwidth = 3\n");
    ExpectBadInput("info " + dir.File("broken.toml"), "broken.toml");
    WriteText(dir.File("typo.toml"), "[hologram]\nwrp_distanse = 0.01\n");
    ExpectBadInput("info " + dir.File("typo.toml"), "hologram.wrp_distanse");
    ExpectBadInput("info --set slm.pitch=small", "slm.pitch");
    ExpectBadInput("info --set slm.wavelengths=[638e-9,520e-9,10e-6]", "slm.wavelengths");
    ExpectBadInput("info --set slm.width=0", "slm.width");
    ExpectBadInput("info --set hologram.trig=quick", "hologram.trig");
    ExpectBadInput("info --set propagate.fft_planner=patient", "propagate.fft_planner");
    ExpectBadInput("info --set =3", "--set");
    ExpectBadInput("nosuchcommand", "nosuchcommand");
    ExpectBadInput("field --points x.ply", "--out");
    EXPECT_TRUE(dir.Entries().size() == 2);  // only the two config files
}

TEST(Cli, FieldBadInputLeavesNoFile) {
    ScopedTempDir dir;
    std::string out = dir.File("f.npy");
    ExpectBadInput("field " + kSmall + " --points " + dir.File("missing.ply") + " --out " + out, "missing.ply");
    WriteText(dir.File("noamp.ply"),
              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
              "end_header\n0 0 0\n");
    ExpectBadInput("field " + kSmall + " --points " + dir.File("noamp.ply") + " --out " + out, "amplitude");
    WriteOnePointPly(dir.File("one.ply"), 0, 0, 0.001);
    ExpectBadInput("field " + kSmall + " --points " + dir.File("one.ply") + " --out " + dir.File("f.png"), "f.png");
    ExpectBadInput("field " + kSmall + " --points " + dir.File("one.ply") + " --channel x --out " + out, "--channel");
    // A point in front of the WRP (z > z_w) has a negative depth.
    WriteOnePointPly(dir.File("front.ply"), 0, 0, 0.003);
    ExpectBadInput("field " + kSmall + " --points " + dir.File("front.ply") + " --out " + out, "depth");
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir.File("f.png")));
}

TEST(Cli, FieldOfOnePointIsCentredOnItsPixel) {
    ScopedTempDir dir;
    // A point above pixel (60, 20) of the 96 x 64 SLM at 1 mm behind the 2 mm WRP.
    const double pitch = 4.5e-6;
    double x = (60 - 47.5) * pitch, y = (31.5 - 20) * pitch;
    WriteOnePointPly(dir.File("one.ply"), x, y, 0.001);
    CommandRun run = Holo("field " + kSmall + " --points " + dir.File("one.ply") + " --no-propagate --out " + dir.File("wrp.npy"));
    ASSERT_EQ(run.status, 0) << run.out;
    ComplexPlane wrp = ReadNpyComplexPlane(dir.File("wrp.npy"));
    ASSERT_EQ(wrp.width, 96);
    ASSERT_EQ(wrp.height, 64);
    // On the WRP the disk has one amplitude within rho_max = d' tan(theta_max) = 12.9 px of
    // the point and nothing beyond: 1 / sqrt(N) over its N pixels under the default
    // hologram.amplitude = "energy" (the point's energy, 1, spread over the disk); the phase at
    // the centre is k d' (mod 2 pi).
    int covered = 0;
    for (const Complex& v : wrp.data) covered += std::abs(v) > 0.0f;
    ASSERT_GT(covered, 500);  // pi 12.9^2 = 523
    const double perPixel = 1.0 / std::sqrt(double(covered));
    EXPECT_NEAR(std::abs(wrp(60, 20)), perPixel, 1e-5 * perPixel);
    EXPECT_NEAR(std::abs(wrp(60 + 12, 20)), perPixel, 1e-5 * perPixel);
    EXPECT_EQ(std::abs(wrp(60 + 14, 20)), 0.0f);
    EXPECT_EQ(std::abs(wrp(60, 20 + 14)), 0.0f);
    double k = 2 * M_PI / 520e-9;
    double expected = std::remainder(k * 0.001, 2 * M_PI);
    EXPECT_NEAR(std::remainder(std::arg(wrp(60, 20)) - expected, 2 * M_PI), 0.0, 1e-3);

    run = Holo("field " + kSmall + " --points " + dir.File("one.ply") + " --out " + dir.File("slm.npy"));
    ASSERT_EQ(run.status, 0) << run.out;
    ComplexPlane slm = ReadNpyComplexPlane(dir.File("slm.npy"));
    EXPECT_EQ(slm.width, 96);
    EXPECT_EQ(slm.height, 64);
}

TEST(Cli, ReconstructBadInput) {
    ScopedTempDir dir;
    std::string out = dir.File("r.png");
    ExpectBadInput("reconstruct " + dir.File("nodir") + " --focus 0.01 --out " + out, "nodir");
    ExpectBadInput("reconstruct " + dir.Path().string() + " --focus 0.01 --out " + out, "no phase maps");
    ExpectBadInput("reconstruct " + dir.Path().string() + " --focus abc --out " + out, "abc");
    ExpectBadInput("reconstruct " + dir.Path().string() + " --focus 0.01 --pupil 1,2 --out " + out, "--pupil");
    ExpectBadInput("reconstruct " + dir.Path().string() + " --focus 0.01 --out " + dir.File("r.jpg"), "r.jpg");
    EXPECT_TRUE(dir.Entries().empty());
}

TEST(Cli, RenderWritesTheContractFilesAndReconstructs) {
    ScopedTempDir dir;
    std::string out = dir.File("run");
    CommandRun run = Holo("render " + kSmall + " --input builtin --frames 2 --out " + out);
    ASSERT_EQ(run.status, 0) << run.out;
    for (const char* name : {"phase_r_000.png", "phase_g_000.png", "phase_b_000.png", "phase_rgb_000.png",
                             "phase_r_001.png", "phase_rgb_001.png", "timings.json", "holo.toml",
                             "channel_power.json"})
        EXPECT_TRUE(fs::exists(fs::path(out) / name)) << name;
    // channel_power.json: the colour balance per frame, the brightest channel of the run at 1.
    std::string power = holo::testing::ReadText((fs::path(out) / "channel_power.json").string());
    for (const char* key : {"\"format\": \"holo channel power\"", "\"power\"", "\"wrp_energy\""})
        EXPECT_NE(power.find(key), std::string::npos) << key;
    double brightest = 0.0;
    const Json powerDoc = Json::Parse(power, "channel_power.json");
    ASSERT_NE(powerDoc.Find("power"), nullptr);
    for (const Json& frame : powerDoc.Find("power")->Items())
        for (const Json& v : frame.Items()) brightest = std::max(brightest, v.AsDouble());
    EXPECT_EQ(brightest, 1.0);
    Image grey = ReadPng((fs::path(out) / "phase_g_000.png").string());
    EXPECT_EQ(grey.width, 96);
    EXPECT_EQ(grey.height, 64);
    EXPECT_EQ(grey.channels, 1);
    EXPECT_EQ(grey.bitDepth, 8);
    Image rgb = ReadPng((fs::path(out) / "phase_rgb_000.png").string());
    EXPECT_EQ(rgb.channels, 3);
    EXPECT_EQ(rgb.bitDepth, 8);
    // timings.json: milliseconds per stage and the counters of the contract.
    std::string timings = holo::testing::ReadText((fs::path(out) / "timings.json").string());
    for (const char* key : {"\"milliseconds\"", "\"scatter\"", "\"shade\"", "\"splat\"", "\"propagate\"",
                            "\"encode\"", "\"total\"", "\"counters\"", "\"points\"", "\"fragments\""})
        EXPECT_NE(timings.find(key), std::string::npos) << key;
    // Where each stage ran: all on the CPU here; builtin points have no scene stages.
    for (const char* key : {"\"stage_devices\"", "\"splat\": \"cpu\"", "\"propagate\": \"cpu\"",
                            "\"encode\": \"cpu\""})
        EXPECT_NE(timings.find(key), std::string::npos) << key << "\n" << timings;
    EXPECT_EQ(timings.find("\"scatter\": \"cpu\""), std::string::npos) << timings;
    // No staging folder left behind.
    for (auto& entry : fs::directory_iterator(out)) EXPECT_NE(entry.path().filename().string()[0], '.');

    run = Holo("reconstruct " + out + " --focus 1.5mm,0.001 --out " + dir.File("rec.png") + " --linear " +
               dir.File("rec.npy"));
    ASSERT_EQ(run.status, 0) << run.out;
    EXPECT_TRUE(fs::exists(dir.File("rec_z1.500mm.png")));
    EXPECT_TRUE(fs::exists(dir.File("rec_z1.000mm.npy")));
    Image image = ReadPng(dir.File("rec_z1.500mm.png"));
    EXPECT_EQ(image.channels, 3);
    EXPECT_EQ(image.width, 96);

    // Without its channel powers a set reconstructs only with equal powers, asked for by name.
    fs::remove(fs::path(out) / "channel_power.json");
    ExpectBadInput("reconstruct " + out + " --focus 1.5mm --out " + dir.File("rec2.png"), "channel_power.json");
    EXPECT_FALSE(fs::exists(dir.File("rec2.png")));
    run = Holo("reconstruct " + out + " --focus 1.5mm --set reconstruct.channel_power=equal --out " +
               dir.File("rec2.png"));
    ASSERT_EQ(run.status, 0) << run.out;
    EXPECT_TRUE(fs::exists(dir.File("rec2.png")));
}

// The same seed gives the same bytes whatever the cache held and the thread count (DESIGN.md
// "Time multiplexing"; docs/propagation.md "FFT plans"): two empty cache folders, 1 and 2
// threads, then the first folder again, warm (its transfer functions read from disk).
TEST(Cli, RenderBytesIndependentOfCacheAndThreads) {
    ScopedTempDir dir;
    auto render = [&](const std::string& name, const std::string& cache, int threads) {
        std::string out = dir.File(name);
        CommandRun run = Holo("render " + kSmall + " --input builtin --points 2000 --save-field --set render.threads=" +
                              std::to_string(threads) + " --set propagate.cache_dir=" + dir.File(cache) + " --out " + out);
        EXPECT_EQ(run.status, 0) << run.out;
        return out;
    };
    const std::string a = render("a", "cache-a", 1), b = render("b", "cache-b", 2), warm = render("warm", "cache-a", 2);
    EXPECT_FALSE(fs::exists(fs::path(dir.File("cache-a")) / "fftw3f.wisdom"));
    for (const char* name : {"phase_r_000.png", "phase_g_000.png", "phase_b_000.png", "phase_rgb_000.png",
                             "field_r_000.npy", "field_g_000.npy", "field_b_000.npy"}) {
        const std::string reference = holo::testing::ReadText((fs::path(a) / name).string());
        EXPECT_FALSE(reference.empty()) << name;
        EXPECT_TRUE(reference == holo::testing::ReadText((fs::path(b) / name).string())) << name;
        EXPECT_TRUE(reference == holo::testing::ReadText((fs::path(warm) / name).string())) << name;
    }
}

TEST(Cli, RenderDemoSceneCountsOcclusionAndSavesFields) {
    ScopedTempDir dir;
    std::string out = dir.File("scene");
    CommandRun run = Holo("render " + kSmall + " --points 3000 --save-field --out " + out);
    ASSERT_EQ(run.status, 0) << run.out;
    std::string timings = holo::testing::ReadText((fs::path(out) / "timings.json").string());
    for (const char* key : {"\"occlusion_rays\"", "\"segments_culled\"", "\"rays\"", "\"occlusion\""})
        EXPECT_NE(timings.find(key), std::string::npos) << key;
    for (const char* c : {"r", "g", "b"}) {
        ComplexPlane field = ReadNpyComplexPlane((fs::path(out) / (std::string("field_") + c + "_000.npy")).string());
        EXPECT_EQ(field.width, 96);
        EXPECT_EQ(field.height, 64);
    }
    ExpectBadInput("render " + kSmall + " --scene " + dir.File("missing.gltf") + " --out " + dir.File("x"), "missing.gltf");
    EXPECT_FALSE(fs::exists(dir.File("x")) && !fs::is_empty(dir.File("x")));
}

// holo bench --json holds the figures every issue names, each positive, at a small SLM (about
// 2 s): the kernel, the ASM, each scatterer, shading, Table 2's stages per n_p and the splat
// throughput with occlusion. The JSON is read back by Python's json module.
TEST(Cli, BenchJsonHoldsEveryFigure) {
    if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "python3 is missing (scripts/install-deps.sh --test)";
    ScopedTempDir dir;
    std::string json = dir.File("bench.json");
    CommandRun run = holo::testing::RunCommand(std::string(HOLO_BINARY) + " bench --quick --json " + kSmall +
                                               " > " + json);
    ASSERT_EQ(run.status, 0) << run.out;
    const std::string check =
        "import json, sys\n"
        "d = json.load(open(sys.argv[1]))\n"
        "keys = ['point_field.fragments_per_second', 'point_field_fast.fragments_per_second',\n"
        "        'asm.milliseconds', 'splat.fragments_per_second', 'shade.rays_per_second',\n"
        "        'scatter.raycast.points_per_second', 'scatter.gbuffer.points_per_second',\n"
        "        'scatter.viewports:3.points_per_second', 'scatter.surface.points_per_second',\n"
        "        'scatter.raycast.10000.milliseconds', 'scatter.viewports:5.100000.milliseconds']\n"
        "keys += ['render.%d.%s.milliseconds' % (n, s) for n in (10000, 100000)\n"
        "         for s in ('total', 'scatter', 'shade', 'occlusion', 'splat', 'propagate', 'encode')]\n"
        "bad = []\n"
        "for k in keys:\n"
        "    v = d\n"
        "    for part in k.split('.'):\n"
        "        v = v.get(part) if isinstance(v, dict) else None\n"
        "    if not isinstance(v, (int, float)) or not v > 0: bad.append(k)\n"
        "print(' '.join(bad)); sys.exit(1 if bad else 0)\n";
    holo::testing::WriteText(dir.File("check.py"), check);
    CommandRun checked = holo::testing::RunCommand("/usr/bin/python3 " + dir.File("check.py") + " " + json);
    EXPECT_EQ(checked.status, 0) << "missing or not positive: " << checked.out;
}

// holo bench --sweep runs Tables 2 and 5 at the given n_p only; a bad count names the option.
TEST(Cli, BenchSweepRunsTheGivenPointCounts) {
    ScopedTempDir dir;
    std::string json = dir.File("bench.json");
    CommandRun run = holo::testing::RunCommand(std::string(HOLO_BINARY) + " bench --sweep 2000 --json " + kSmall +
                                               " > " + json);
    ASSERT_EQ(run.status, 0) << run.out;
    const std::string text = holo::testing::ReadText(json);
    EXPECT_NE(text.find("\"2000\""), std::string::npos) << text;
    EXPECT_EQ(text.find("\"10000\""), std::string::npos) << text;
    ExpectBadInput("bench --sweep 0 " + kSmall, "--sweep");
}

TEST(Cli, RenderBadInputWritesNothing) {
    ScopedTempDir dir;
    std::string out = dir.File("run");
    ExpectBadInput("render " + kSmall + " --input " + dir.File("none.ply") + " --out " + out, "none.ply");
    ExpectBadInput("render " + kSmall + " --input builtin --frames 0 --out " + out, "render.frames");
    ExpectBadInput("render " + kSmall + " --input builtin --points -5 --out " + out, "render.points");
    ExpectBadInput("render --input builtin --points 1e12 --out " + out, "GiB");
    EXPECT_FALSE(fs::exists(out) && !fs::is_empty(out));
}

}  // namespace
}  // namespace holo

namespace holo {
namespace {

// Issue 16's reproductions through the real executable. `timeout` turns a regression into a
// hang of at most a minute, reported as status 124.
CommandRun HoloBounded(const std::string& arguments, const std::string& environment = "") {
    return holo::testing::RunCommand(environment + " timeout 60 " + std::string(HOLO_BINARY) + " " + arguments);
}

void ExpectBoundedBadInput(const std::string& arguments, const std::string& mustName,
                           const std::string& environment = "") {
    SCOPED_TRACE(arguments);
    CommandRun run = HoloBounded(arguments, environment);
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find(mustName), std::string::npos) << run.out;
    ASSERT_FALSE(run.out.empty());
    EXPECT_EQ(run.out.find('\n'), run.out.size() - 1) << run.out;
}

TEST(CliHostile, HugeCoordinatesAreRefusedBeforeEmbree) {
    ScopedTempDir dir;
    std::string out = dir.File("p.ply");
    ExpectBoundedBadInput("points " + kSmall + " --set 'scene.camera_position=[2e18,0,0]' --out " + out,
                          "scene.camera_position");
    WriteText(dir.File("far.obj"), "v 0 0 0\nv 1 0 0\nv 0 1e19 0\nf 1 2 3\n");
    ExpectBoundedBadInput("points " + kSmall + " --scene " + dir.File("far.obj") + " --out " + out, "far.obj");
    WriteText(dir.File("light.toml"), "[[scene.lights]]\nposition = [1e19, 0, 0]\n");
    ExpectBoundedBadInput("points " + dir.File("light.toml") + " " + kSmall + " --out " + out,
                          "scene.lights[0].position");
    WriteText(dir.File("inf.toml"), "[[scene.lights]]\nintensity = inf\n");
    ExpectBoundedBadInput("points " + dir.File("inf.toml") + " " + kSmall + " --out " + out,
                          "scene.lights[0].intensity");
    EXPECT_FALSE(fs::exists(out));
}

TEST(CliHostile, MalformedPlyScenesNeitherHangNorCrash) {
    ScopedTempDir dir;
    std::string out = dir.File("p.ply");
    WriteText(dir.File("h.ply"), "ply\nformat ascii 1.0\n");
    ExpectBoundedBadInput("points " + kSmall + " --scene " + dir.File("h.ply") + " --out " + out, "h.ply");
    std::string nul = "ply\nformat ascii 1.0\n";
    nul.push_back('\0');
    WriteText(dir.File("n.ply"), nul);
    ExpectBoundedBadInput("points " + kSmall + " --scene " + dir.File("n.ply") + " --out " + out, "n.ply");
    WriteText(dir.File("c.ply"), "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n"
                                 "property float y\nproperty float z\nend_header\n0 0 0\n");
    ExpectBoundedBadInput("points " + kSmall + " --scene " + dir.File("c.ply") + " --out " + out, "c.ply");
    EXPECT_FALSE(fs::exists(out));
}

TEST(CliHostile, SizesAreRangeCheckedNamingTheKey) {
    ScopedTempDir dir;
    std::string out = dir.File("f.npy");
    ExpectBoundedBadInput("info --set slm.width=4294967424", "slm.width");
    ExpectBoundedBadInput("field --set hologram.wrp_distance=1e12 --points builtin --out " + out,
                          "hologram.wrp_distance");
    ExpectBoundedBadInput("render --input builtin --points 9223372036854775807 --out " + dir.File("run"),
                          "render.points");
    ExpectBoundedBadInput("points --points 1000000000000 --out " + dir.File("p.ply"), "render.points");
    // Up-front memory checks for the commands that allocate by size, naming what sets it.
    // (HOLO_MEMORY_BYTES stands in for a smaller machine.)
    ExpectBoundedBadInput("field " + kSmall + " --set slm.width=2048 --set slm.height=2048 --points builtin --out " + out,
                          "slm.width x slm.height", "HOLO_MEMORY_BYTES=100000000");
    ExpectBoundedBadInput("points " + kSmall + " --points 1000000 --out " + dir.File("p.ply"), "render.points",
                          "HOLO_MEMORY_BYTES=100000000");
    // holo eval: its largest frame, before DIR is made; holo view: before any window opens.
    ExpectBoundedBadInput("eval --quick --no-plots --out " + dir.File("eval"), "eval.slm_scale",
                          "HOLO_MEMORY_BYTES=1000000");
    ExpectBoundedBadInput("view " + kSmall + " --input builtin --points 1000000", "render.points",
                          "HOLO_MEMORY_BYTES=1000000");
    EXPECT_TRUE(dir.Entries().empty());
}

TEST(CliHostile, ReconstructBadFrameNumberAndBadLinearWriteNothing) {
    ScopedTempDir dir;
    std::string run = dir.File("run");
    ASSERT_EQ(Holo("render " + kSmall + " --input builtin --out " + run).status, 0);
    // A frame number beyond int in a file name: was "holo: stoi", exit status 1.
    fs::copy_file(fs::path(run) / "phase_r_000.png", fs::path(run) / "phase_r_99999999999.png");
    ExpectBoundedBadInput("reconstruct " + run + " --focus 1mm --out " + dir.File("r.png"), "phase_r_99999999999.png");
    fs::remove(fs::path(run) / "phase_r_99999999999.png");
    // A --linear that cannot be written: checked before F.png is written.
    ExpectBoundedBadInput("reconstruct " + run + " --focus 1mm --out " + dir.File("r.png") + " --linear " +
                              dir.File("nodir/r.npy"),
                          "nodir/r.npy");
    fs::create_directory(dir.File("isdir.npy"));
    ExpectBoundedBadInput("reconstruct " + run + " --focus 1mm --out " + dir.File("r.png") + " --linear " +
                              dir.File("isdir.npy"),
                          "isdir.npy");
    ExpectBoundedBadInput("reconstruct " + run + " --focus 1mm --out " + dir.File("r.png"), "phase maps",
                          "HOLO_MEMORY_BYTES=100000");
    EXPECT_FALSE(fs::exists(dir.File("r.png")));
    for (auto& entry : fs::directory_iterator(dir.Path()))
        EXPECT_EQ(entry.path().filename().string().find(".holo-partial"), std::string::npos);
}

TEST(CliHostile, FailedRenderRemovesTheOutFolderItCreated) {
    ScopedTempDir dir;
    // A point in front of the WRP fails at frame time, after the output folder was made.
    WriteOnePointPly(dir.File("front.ply"), 0, 0, 0.003);
    ExpectBoundedBadInput("render " + kSmall + " --input " + dir.File("front.ply") + " --out " + dir.File("new/run"),
                          "depth");
    EXPECT_FALSE(fs::exists(dir.File("new")));
}

TEST(CliHostile, SignalLeavesNoStagingAndTheNextRunCleansStaleOnes) {
    ScopedTempDir dir;
    std::string out = dir.File("run");
    // SIGTERM as soon as the staging folder exists; the run dies of the signal, nothing is left.
    // holo is the background job itself, so that $! is its pid (not a subshell's).
    std::string script = std::string(HOLO_BINARY) + " render " + kSmall + " --input builtin --frames 100000 --out " +
                         out + " > /dev/null 2>&1 & pid=$!; for i in $(seq 600); do ls -a " + out +
                         " 2>/dev/null | grep -q holo-partial && break; sleep 0.05; done; "
                         "sleep 0.2; kill -TERM $pid; wait $pid; echo status=$?";
    CommandRun killed = holo::testing::RunCommand("bash -c '" + script + "'");
    EXPECT_NE(killed.out.find("status=143"), std::string::npos) << killed.out;  // 128 + SIGTERM
    EXPECT_FALSE(fs::exists(out)) << "the folder the killed run created is left";
    // SIGKILL cannot be caught: the next run into the folder removes the dead run's staging.
    fs::create_directories(dir.File("run/.holo-partial-999999999"));
    WriteText(dir.File("run/.holo-partial-999999999/phase_r_000.png"), "partial");
    ASSERT_EQ(Holo("render " + kSmall + " --input builtin --out " + out).status, 0);
    EXPECT_FALSE(fs::exists(dir.File("run/.holo-partial-999999999")));
}

}  // namespace
}  // namespace holo
