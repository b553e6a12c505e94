// The Vulkan backend against the CPU backend on the same points and segment masks (issue 11):
// the WRP, the SLM field and the encoded phase levels, and a whole `holo render` of the demo
// scene both ways. Small sizes, for lavapipe in CI. Where no Vulkan device is present (or holo
// was built without HOLO_VULKAN) every test says so and is skipped.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "holo/encode/lut.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/holo.h"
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
    return num == 0.0 ? 0.0 : std::sqrt(num / den);  // both empty (a plane no point reached): equal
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
    KernelStats kernel;
    std::array<double, kChannels> energy{};  // WrpEnergy, where RunBackend had the options
};

Frame RunBackend(FrameBackend& backend, const TestPoints& t, bool propagate, const RunOptions* options = nullptr) {
    Frame f;
    backend.Splat(t.points, t.masks.data(), f.kernel);
    if (options) f.energy = backend.WrpEnergy(t.points, t.masks.data(), *options);
    if (propagate) backend.Propagate();
    backend.Encode(f.levels, &f.fields, f.stats);
    // A joined preparation's colour balance comes with the frame (as FrameRenderer::Finish takes it).
    if (const auto energy = backend.EncodedWrpEnergy(); options && energy) f.energy = *energy;
    return f;
}

// Recording-plane layouts (hologram.wrp, docs/propagation.md "Recording planes"), given the
// run's z_w: "paper" (one plane at d' = 0), "slm" (K = 0, straight onto the SLM), or a list of
// depths as fractions of d_max.
RecordingPlanes PlanesFor(const RunOptions& options, const std::string& layout) {
    if (layout == "paper") return PaperPlanes();
    if (layout == "slm") return SlmPlane(options.hologram.wrpDistance);
    RecordingPlanes planes;
    planes.depths.clear();
    for (char c : layout) planes.depths.push_back(options.hologram.dMax * double(c - '0') / 10.0);
    return planes;
}

struct Variant {
    const char* name;
    std::vector<std::string> sets;
    std::string planes = "paper";  // PlanesFor
};

class VulkanAgainstCpu : public ::testing::TestWithParam<Variant> {};

// A comparison's inputs: a 96 x 64 SLM with the variant's keys, linear LUTs, 600 points.
struct Comparison {
    Comparison(const Variant& variant, uint64_t seed)
        : options(Options(96, 64, variant.sets)),
          layout(ChooseWrpLayout(options)),
          points(MakePoints(options, layout, 600, seed)) {}
    RunOptions options;
    WrpLayout layout;
    std::array<Lut, kChannels> luts{Lut::Linear(), Lut::Linear(), Lut::Linear()};
    TestPoints points;
};

// Runs both backends on the same points, without propagation (the WRP window) and with (the
// SLM field): the fragment counts equal, every channel's field within 1e-4 relative L2 and
// 99% of the levels within one step; prints each error, which is also recorded as a property
// named after `name`.
void CompareFrames(FrameBackend& reference, FrameBackend& tested, const TestPoints& t, const std::string& name) {
    for (bool propagate : {false, true}) {
        const Frame expected = RunBackend(reference, t, propagate);
        const Frame test = RunBackend(tested, t, propagate);
        // The fragments the shader counted per workgroup, against the reference's count:
        // the same row spans and segment boundaries, in double on both sides.
        EXPECT_EQ(test.kernel.fragments, expected.kernel.fragments);
        EXPECT_GT(expected.kernel.fragments, 0u);
        for (int c = 0; c < kChannels; ++c) {
            const double error = RelativeL2(test.fields[c], expected.fields[c]);
            ::testing::Test::RecordProperty(fmt::format("{}_{}_channel{}", name, propagate ? "slm" : "wrp", c),
                                          fmt::format("{:.3g}", error));
            fmt::print("{} {} channel {}: relative L2 {:.3g}\n", name, propagate ? "SLM" : "WRP", c, error);
            EXPECT_LT(error, 1e-4) << (propagate ? "SLM" : "WRP") << " channel " << c;
            if (propagate) {
                const double within = WithinOneLevel(test.levels[c], expected.levels[c]);
                fmt::print("  levels within one step: {:.5f}\n", within);
                EXPECT_GE(within, 0.99) << "channel " << c;
            }
        }
        EXPECT_EQ(test.stats.labels.count("device"), 1u);
    }
}

// WRP (the SLM window of it, before propagation) and SLM field, all three channels, 600
// points with masks. Tolerance 1e-4 relative L2 (the issue's); measured on lavapipe
// (llvmpipe, Mesa 25.0.7, LLVM 15): at most 3.2e-6 on the WRP and 5.0e-6 on the SLM over
// the variants: the same float formulas summed in the same order; what differs is FMA
// contraction and the column offset (exact in double here, stepped in float by the CPU's
// vector loop). Levels: tolerance 99% within one step, measured 100%. double_phase: coded on
// the device (VulkanFrame.DoublePhaseCodedOnTheDevice has its own figures).
TEST_P(VulkanAgainstCpu, FieldsAndLevels) {
    HOLO_REQUIRE_VULKAN();
    const Comparison setup(GetParam(), 7);
    const RunOptions& options = setup.options;
    const WrpLayout& layout = setup.layout;
    const auto& luts = setup.luts;
    const TestPoints& t = setup.points;
    std::unique_ptr<FrameBackend> cpu = MakeCpuFrameBackend(options, layout, luts);
    std::unique_ptr<FrameBackend> gpu = MakeFrameBackend(
        [&] {
            RunOptions o = options;
            o.render.backend = RenderBackend::Vulkan;
            return o;
        }(),
        layout, luts);
    const RecordingPlanes planes = PlanesFor(options, GetParam().planes);
    cpu->UsePlanes(planes);
    gpu->UsePlanes(planes);
    CompareFrames(*cpu, *gpu, t, GetParam().name);
}

INSTANTIATE_TEST_SUITE_P(Vulkan, VulkanAgainstCpu,
                         ::testing::Values(Variant{"accurate", {}}, Variant{"fast", {"hologram.trig=\"fast\""}},
                                           Variant{"inverse_r", {"hologram.inverse_r=true"}},
                                           Variant{"radius_half", {"hologram.radius_scale=0.5"}},
                                           Variant{"double_phase", {"encode.double_phase=true"}},
                                           Variant{"linear", {"propagate.padding=\"linear\""}},
                                           Variant{"on_slm", {}, "slm"},
                                           Variant{"two_planes", {}, "28"},
                                           Variant{"three_planes_linear", {"propagate.padding=\"linear\""}, "159"},
                                           Variant{"one_plane_inside", {}, "5"}),
                         [](const auto& info) { return std::string(info.param.name); });

// Double-phase coding on the device (encode.comp modes 1 and 2, the CPU's DoublePhaseAt):
// the levels alone come back, against the CPU backend's, on the planes' grid, the linear
// padding's and three planes. Tolerance: 99% within one step (the issue's); measured on
// lavapipe 100% within one step and 99.98 to 100% equal (one pixel in 6144 at most: its phase within a
// float rounding of a LUT bin's edge may fall either side). With the fields asked for the
// same levels, and the fields read back.
TEST(VulkanFrame, DoublePhaseCodedOnTheDevice) {
    HOLO_REQUIRE_VULKAN();
    for (const Variant& variant : {Variant{"guard", {"encode.double_phase=true"}},
                                   Variant{"linear", {"encode.double_phase=true", "propagate.padding=\"linear\""}},
                                   Variant{"three_planes", {"encode.double_phase=true"}, "159"}}) {
        const Comparison setup(variant, 11);
        std::unique_ptr<FrameBackend> cpu = MakeCpuFrameBackend(setup.options, setup.layout, setup.luts);
        RunOptions vulkan = setup.options;
        vulkan.render.backend = RenderBackend::Vulkan;
        std::unique_ptr<FrameBackend> gpu = MakeFrameBackend(vulkan, setup.layout, setup.luts);
        const RecordingPlanes planes = PlanesFor(setup.options, variant.planes);
        cpu->UsePlanes(planes);
        gpu->UsePlanes(planes);
        const Frame expected = RunBackend(*cpu, setup.points, true);
        KernelStats kernel;
        gpu->Splat(setup.points.points, setup.points.masks.data(), kernel);
        gpu->Propagate();
        gpu->Submit(false);
        std::array<std::vector<uint8_t>, kChannels> levels;
        Stats stats;
        gpu->Encode(levels, nullptr, stats);
        EXPECT_EQ(stats.counters.count("fields_read_back_bytes"), 0u) << variant.name;
        const Frame withFields = RunBackend(*gpu, setup.points, true);
        EXPECT_GT(withFields.stats.counters.at("fields_read_back_bytes"), 0) << variant.name;
        for (int c = 0; c < kChannels; ++c) {
            const std::vector<uint8_t>& reference = expected.levels[c];
            ASSERT_EQ(levels[c].size(), reference.size());
            std::size_t equal = 0;
            for (std::size_t i = 0; i < reference.size(); ++i) equal += levels[c][i] == reference[i];
            const double within = WithinOneLevel(levels[c], reference);
            fmt::print("double-phase {} channel {}: levels equal {:.5f}, within one step {:.5f}\n", variant.name, c,
                       double(equal) / double(reference.size()), within);
            EXPECT_GE(within, 0.99) << variant.name << " channel " << c;
            EXPECT_EQ(withFields.levels[c], levels[c]) << variant.name << " channel " << c;
        }
    }
}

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

// The frame renderer with recording planes inside the scene (hologram.wrp = 2, the planes the
// CPU's layout choice places) and the linear padding (the CPU's default): both backends, the
// same fields within 1e-4 and the same fragment count. Then progressive accumulation (the
// API's refine): three batches and, after a reset, one more, each the sum of its batches on
// both backends.
TEST(VulkanFrame, RecordingPlanesAndRefine) {
    HOLO_REQUIRE_VULKAN();
    // The rays on the CPU on both sides (render.rays): the splat, propagation and encoding are
    // compared; the GPU's rays have their own tests (vulkan_rays_test.cpp).
    RunOptions options = Options(160, 90, {"render.points=3000", "hologram.wrp=2", "propagate.padding=\"linear\"",
                                           "render.rays=\"cpu\""});
    FrameRenderer cpu(options, MakePointSource(options, ""));
    options.render.backend = RenderBackend::Vulkan;
    FrameRenderer gpu(options, MakePointSource(options, ""));
    auto compare = [&](const FrameResult& test, const FrameResult& reference, const std::string& what) {
        EXPECT_EQ(test.stats.counters.at("fragments"), reference.stats.counters.at("fragments")) << what;
        EXPECT_EQ(test.stats.counters.at("recording_planes"), 2) << what;
        for (int c = 0; c < kChannels; ++c) {
            const double error = RelativeL2(test.fields[c], reference.fields[c]);
            const double within = WithinOneLevel(test.levels[c], reference.levels[c]);
            fmt::print("{} channel {}: relative L2 {:.3g}, within one level {:.5f}\n", what, c, error, within);
            EXPECT_LT(error, 1e-4) << what << " channel " << c;
            EXPECT_GE(within, 0.99) << what << " channel " << c;
        }
    };
    compare(gpu.Render(0, true), cpu.Render(0, true), "two planes, linear padding");
    for (int batch = 0; batch < 3; ++batch)
        compare(gpu.Accumulate(batch, true), cpu.Accumulate(batch, true), fmt::format("refine batch {}", batch));
    EXPECT_EQ(gpu.AccumulatedFrames(), 3);
    cpu.ResetAccumulation();
    gpu.ResetAccumulation();
    compare(gpu.Accumulate(5, true), cpu.Accumulate(5, true), "refine after reset");
    // The pipelined loop of holo render (frame f's device work beside frame f + 1's rays).
    gpu.RenderSequence(6, 2, true, [&](int f, FrameResult& result) {
        compare(result, cpu.Render(f, true), fmt::format("sequence frame {}", f));
    });
    // The next frame submitted before this one is handed over (a GPU's order; lavapipe's
    // device shares the host's cores, so only HOLO_NEXT_FRAME_FIRST asks it there).
    setenv("HOLO_NEXT_FRAME_FIRST", "1", 1);
    gpu.RenderSequence(8, 3, true, [&](int f, FrameResult& result) {
        compare(result, cpu.Render(f, true), fmt::format("sequence, next frame first, frame {}", f));
    });
    unsetenv("HOLO_NEXT_FRAME_FIRST");
}

// The C++ API's refine on the Vulkan backend (it used to be refused there), on two recording
// planes (an explicit layout: "auto" is the paper's plane on Vulkan): three batches,
// each call's phase maps within one step of the CPU backend's for 99% of pixels (measured 100%).
TEST(VulkanApi, RefineMatchesTheCpuBackend) {
    HOLO_REQUIRE_VULKAN();
    const std::vector<std::string> common{"slm.width=96", "slm.height=64", "render.points=1500",
                                          "propagate.padding=\"guard\"", "hologram.wrp=2",
                                          "render.rays=\"cpu\""};
    std::vector<std::string> vulkan = common;
    vulkan.push_back("render.backend=\"vulkan\"");
    holo::Renderer cpu(common), gpu(vulkan);
    cpu.LoadScene("");
    gpu.LoadScene("");
    const std::size_t pixels = std::size_t(cpu.Width()) * std::size_t(cpu.Height());
    std::array<std::vector<uint8_t>, kChannels> a, b;
    for (int c = 0; c < kChannels; ++c) a[c].resize(pixels), b[c].resize(pixels);
    for (int batch = 0; batch < 3; ++batch) {
        cpu.Refine({{a[0].data(), a[1].data(), a[2].data()}});
        gpu.Refine({{b[0].data(), b[1].data(), b[2].data()}});
        for (int c = 0; c < kChannels; ++c) {
            const double within = WithinOneLevel(b[c], a[c]);
            fmt::print("refine batch {} channel {}: within one level {:.5f}\n", batch, c, within);
            EXPECT_GE(within, 0.99) << "batch " << batch;
        }
    }
    EXPECT_EQ(gpu.AccumulatedBatches(), 3);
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

// render.device (docs/gpu.md "Choosing the device"): the device "auto" takes, named by its
// index and by part of its name, runs the backend (timings.json names it); a value naming no
// device exits 2 with one line naming the key and writes nothing, on the backend and on the
// CPU backend's GPU rays; holo info --devices marks the device. In process: once the device
// is made, "auto" and values naming it are accepted, one naming another device is refused.
TEST(VulkanCli, DeviceChoice) {
    HOLO_REQUIRE_VULKAN();
    std::optional<std::size_t> chosen;
    std::string why;
    const std::vector<GpuDeviceInfo> devices = ListVulkanDevices("auto", chosen, why);
    ASSERT_TRUE(chosen.has_value()) << why;
    const std::string name = devices[*chosen].name;
    const std::string part = name.substr(0, std::min<std::size_t>(name.size(), 6));
    const testing::ScopedTempDir dir;
    const std::string common = "render --points 500 --frames 1 --set slm.width=96 --set slm.height=64";
    for (const std::string& value : {fmt::format("{}", *chosen), fmt::format("'\"{}\"'", part)}) {
        const std::filesystem::path out = dir.Path() / fmt::format("run{}", value.size());
        const testing::CommandRun run = testing::RunHolo(
            fmt::format("{} --backend vulkan --set render.device={} --out {}", common, value, out.string()));
        ASSERT_EQ(run.status, 0) << value << ": " << run.out;
        EXPECT_NE(testing::ReadText((out / "timings.json").string()).find(fmt::format("\"device\": \"{}\"", name)),
                  std::string::npos)
            << value;
    }
    for (const char* backend : {"--backend vulkan", "--backend cpu --set render.rays='\"gpu\"'"}) {
        const std::filesystem::path out = dir.Path() / "none";
        const testing::CommandRun run = testing::RunHolo(fmt::format(
            "{} {} --set render.device='\"no such device\"' --out {}", common, backend, out.string()));
        EXPECT_EQ(run.status, 2) << backend << ": " << run.out;
        EXPECT_NE(run.out.find("holo: render.device = \"no such device\": "), std::string::npos) << run.out;
        EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
        EXPECT_FALSE(std::filesystem::exists(out)) << backend;
    }
    const testing::CommandRun info = testing::RunHolo("info --devices");
    EXPECT_EQ(info.status, 0) << info.out;
    EXPECT_NE(info.out.find(fmt::format("* [{}] {}", *chosen, name)), std::string::npos) << info.out;
    // Its capabilities as the context found them (the mesh splat's checks and shaderInt64).
    EXPECT_NE(info.out.find(fmt::format("mesh splat {}, shaderInt64 {}", VulkanMeshProblem().empty() ? "yes" : "no",
                                        VulkanDevicePrepareProblem().empty() ? "yes" : "no")),
              std::string::npos)
        << info.out;

    VulkanProblem();  // the process's device, made with "auto"
    EXPECT_NO_THROW(SetVulkanDevice("auto"));
    EXPECT_NO_THROW(SetVulkanDevice(fmt::format("{}", *chosen)));
    EXPECT_THROW(SetVulkanDevice("no such device"), InputError);
    for (std::size_t i = 0; i < devices.size(); ++i)
        if (i != *chosen && devices[i].unusable.empty()) {
            EXPECT_THROW(SetVulkanDevice(fmt::format("{}", i)), InputError);
        }
}

// render.splat = "mesh" (docs/gpu.md "The mesh path"): tested where the device has
// VK_EXT_mesh_shader and its features, skipped with the reason elsewhere.
#define HOLO_REQUIRE_MESH_SPLAT()                                                            \
    do {                                                                                     \
        HOLO_REQUIRE_VULKAN();                                                               \
        const std::string problem = VulkanMeshProblem();                                     \
        if (!problem.empty()) GTEST_SKIP() << "no mesh splat on this device: " << problem; \
    } while (0)

class VulkanMeshAgainstCompute : public ::testing::TestWithParam<Variant> {};

// The mesh path against the compute path on the same points and masks (600 points, every
// mask kind): the same fragments (counted per tile on both). Vulkan blends in primitive order,
// which the draw list keeps in point order per slot, so each pixel adds its disks in the
// compute path's order; what may differ is FMA contraction of the sum. Tolerance 1e-4 relative
// L2 on the WRP and the SLM, levels 99% within one step; measured on lavapipe (llvmpipe, Mesa
// 25): 0 (the same bits), levels 100%.
TEST_P(VulkanMeshAgainstCompute, FieldsAndLevels) {
    HOLO_REQUIRE_MESH_SPLAT();
    const Comparison setup(GetParam(), 11);
    RunOptions computeOptions = setup.options, meshOptions = setup.options;
    computeOptions.render.backend = meshOptions.render.backend = RenderBackend::Vulkan;
    meshOptions.render.splat = SplatPath::Mesh;
    std::unique_ptr<FrameBackend> compute = MakeFrameBackend(computeOptions, setup.layout, setup.luts);
    std::unique_ptr<FrameBackend> mesh = MakeFrameBackend(meshOptions, setup.layout, setup.luts);
    const RecordingPlanes planes = PlanesFor(setup.options, GetParam().planes);
    compute->UsePlanes(planes);
    mesh->UsePlanes(planes);
    CompareFrames(*compute, *mesh, setup.points, std::string("mesh_") + GetParam().name);
}

INSTANTIATE_TEST_SUITE_P(Vulkan, VulkanMeshAgainstCompute,
                         ::testing::Values(Variant{"accurate", {}}, Variant{"fast", {"hologram.trig=\"fast\""}},
                                           Variant{"inverse_r", {"hologram.inverse_r=true"}},
                                           Variant{"two_planes", {}, "28"}),
                         [](const auto& info) { return std::string(info.param.name); });

// The splat's preparation on the device (docs/gpu.md "Preparation on the device":
// prepare.comp, scan.comp, sort.comp) against the host's (the CPU's PrepareDisk and counting
// sort), both in the Vulkan backend, read when a backend is made: HOLO_VULKAN_PREPARE.
#define HOLO_REQUIRE_DEVICE_PREPARE()                                                                \
    do {                                                                                             \
        HOLO_REQUIRE_VULKAN();                                                                       \
        const std::string problem = VulkanDevicePrepareProblem();                                    \
        if (!problem.empty()) GTEST_SKIP() << "no preparation on this device: " << problem;        \
    } while (0)

struct PrepareChoice {
    explicit PrepareChoice(const char* value) { setenv("HOLO_VULKAN_PREPARE", value, 1); }
    ~PrepareChoice() { unsetenv("HOLO_VULKAN_PREPARE"); }
    PrepareChoice(const PrepareChoice&) = delete;
    PrepareChoice& operator=(const PrepareChoice&) = delete;
};

std::unique_ptr<FrameBackend> VulkanBackendPreparedOn(const char* where, RunOptions options, const WrpLayout& layout,
                                                      const std::array<Lut, kChannels>& luts) {
    const PrepareChoice choice(where);
    options.render.backend = RenderBackend::Vulkan;
    return MakeFrameBackend(options, layout, luts);
}

// Both preparations on the same points and masks, without propagation and with: the same
// binned points, disk-tile pairs and fragments (the same double arithmetic decides the pixel
// spans, planes and tiles); the fields within 1e-4 relative L2 and the levels within one step
// for 99% (a GPU may contract a double multiply-add into an FMA). On a device that runs on
// the host's cores (lavapipe) the arithmetic is the same IEEE operations and each bin is back
// in point order, so the fields are the same bits: there the test asks for relative L2 0,
// which a bin left in the atomics' order fails. The colour balance the device's preparation
// sums (WrpEnergy) against the host's EstimateWrpEnergy: the same bits on lavapipe, within
// 1e-12 relative anywhere.
void ComparePreparations(FrameBackend& host, FrameBackend& device, const TestPoints& t, const std::string& name,
                         const RunOptions& options) {
    const std::array<double, kChannels> energy = EstimateWrpEnergy(t.points, t.masks.data(), options);
    for (bool propagate : {false, true}) {
        const Frame expected = RunBackend(host, t, propagate, &options);
        const Frame test = RunBackend(device, t, propagate, &options);
        for (int c = 0; c < kChannels; ++c) {
            EXPECT_EQ(expected.energy[c], energy[c]) << name << " channel " << c;
            EXPECT_NEAR(test.energy[c], energy[c], 1e-12 * energy[c]) << name << " channel " << c;
            if (VulkanDeviceIsCpu()) {
                EXPECT_EQ(test.energy[c], energy[c]) << name << " channel " << c;
            }
        }
        EXPECT_EQ(test.kernel.points, expected.kernel.points);
        EXPECT_EQ(test.kernel.diskTiles, expected.kernel.diskTiles);
        EXPECT_EQ(test.kernel.fragments, expected.kernel.fragments);
        EXPECT_GT(expected.kernel.fragments, 0u);
        EXPECT_EQ(test.stats.labels.at("device_splat_prepare"), test.stats.labels.at("device"));
        EXPECT_EQ(expected.stats.labels.at("device_splat_prepare"), "cpu");
        EXPECT_EQ(test.stats.milliseconds.count("gpu_prepare"), test.stats.milliseconds.count("gpu_splat"));
        for (int c = 0; c < kChannels; ++c) {
            const double error = RelativeL2(test.fields[c], expected.fields[c]);
            ::testing::Test::RecordProperty(fmt::format("{}_{}_channel{}", name, propagate ? "slm" : "wrp", c),
                                          fmt::format("{:.3g}", error));
            fmt::print("prepare {} {} channel {}: relative L2 {:.3g}\n", name, propagate ? "SLM" : "WRP", c, error);
            EXPECT_LT(error, 1e-4);
            if (VulkanDeviceIsCpu()) {
                EXPECT_EQ(error, 0.0) << name << " channel " << c;
            }
            if (propagate) {
                EXPECT_GE(WithinOneLevel(test.levels[c], expected.levels[c]), 0.99) << "channel " << c;
            }
        }
    }
}

class VulkanPrepareOnDevice : public ::testing::TestWithParam<Variant> {};

// 600 points with every mask kind, on every layout of recording planes the backend has
// (converging waves for points in front of a plane, the energy rule's widened disks for the
// points on a plane and their exact form, 1/R's series, the paper's amplitude). Measured on
// lavapipe (llvmpipe, Mesa 25.0.7): relative L2 0 in every variant, channel and stage.
TEST_P(VulkanPrepareOnDevice, SameDisksBinsAndFields) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    const Comparison setup(GetParam(), 13);
    std::unique_ptr<FrameBackend> host = VulkanBackendPreparedOn("host", setup.options, setup.layout, setup.luts);
    std::unique_ptr<FrameBackend> device = VulkanBackendPreparedOn("gpu", setup.options, setup.layout, setup.luts);
    const RecordingPlanes planes = PlanesFor(setup.options, GetParam().planes);
    host->UsePlanes(planes);
    device->UsePlanes(planes);
    ComparePreparations(*host, *device, setup.points, GetParam().name, setup.options);
}

INSTANTIATE_TEST_SUITE_P(Vulkan, VulkanPrepareOnDevice,
                         ::testing::Values(Variant{"accurate", {}}, Variant{"fast", {"hologram.trig=\"fast\""}},
                                           Variant{"inverse_r", {"hologram.inverse_r=true"}},
                                           Variant{"paper_amplitude", {"hologram.amplitude=\"paper\""}},
                                           Variant{"paper_amplitude_inverse_r",
                                                   {"hologram.amplitude=\"paper\"", "hologram.inverse_r=true"}},
                                           Variant{"on_slm", {}, "slm"}, Variant{"two_planes", {}, "28"},
                                           Variant{"three_planes_linear", {"propagate.padding=\"linear\""}, "159"}),
                         [](const auto& info) { return std::string(info.param.name); });

class VulkanMeshPreparedOnDevice : public ::testing::TestWithParam<Variant> {};

// render.splat = "mesh" on the device's preparation (prepare.comp's draw lists: each
// workgroup's drawn points counted per slot, scanned, written in point order) against the mesh
// path on the host's (its counting sort into the draw list), both in the Vulkan backend: the
// same binned points, disk-tile pairs and fragments, the fields within 1e-4 (0 on lavapipe: the
// same lists in the same order draw the same additions), the energies as
// ComparePreparations asks. 600 points with every mask kind over 10 workgroups, on one to
// three recording planes. Measured on lavapipe: relative L2 0 in every variant.
TEST_P(VulkanMeshPreparedOnDevice, SameDrawListsAndFields) {
    HOLO_REQUIRE_MESH_SPLAT();
    HOLO_REQUIRE_DEVICE_PREPARE();
    const Comparison setup(GetParam(), 19);
    RunOptions options = setup.options;
    options.render.splat = SplatPath::Mesh;
    std::unique_ptr<FrameBackend> host = VulkanBackendPreparedOn("host", options, setup.layout, setup.luts);
    std::unique_ptr<FrameBackend> device = VulkanBackendPreparedOn("gpu", options, setup.layout, setup.luts);
    const RecordingPlanes planes = PlanesFor(options, GetParam().planes);
    host->UsePlanes(planes);
    device->UsePlanes(planes);
    ComparePreparations(*host, *device, setup.points, std::string("mesh_") + GetParam().name, options);
}

// The mesh path's draws on the device's lists (prepare.comp pass 3 writes each draw's range
// and indirect command; no list length comes to the host, so the preparation joins the frame
// from the first frame on: splat_prepare_waits 0). HOLO_VULKAN_MESH_DRAW_DISKS=7 splits each
// slot's list of some 200 disks into draws of 7 (on the host's lists too): the fields are the
// host preparation's (ComparePreparations), as with one draw a slot; "0" is an input error.
TEST(VulkanMeshPreparedOnDevice, ManyDrawsASlotWithoutAWait) {
    HOLO_REQUIRE_MESH_SPLAT();
    HOLO_REQUIRE_DEVICE_PREPARE();
    const Comparison setup(Variant{"accurate", {}}, 19);
    RunOptions options = setup.options;
    options.render.splat = SplatPath::Mesh;
    std::unique_ptr<FrameBackend> host = VulkanBackendPreparedOn("host", options, setup.layout, setup.luts);
    std::unique_ptr<FrameBackend> device = VulkanBackendPreparedOn("gpu", options, setup.layout, setup.luts);
    host->UsePlanes(PaperPlanes());
    device->UsePlanes(PaperPlanes());
    const Frame first = RunBackend(*device, setup.points, true, &options);
    EXPECT_EQ(first.stats.counters.at("splat_prepare_waits"), 0);
    ComparePreparations(*host, *device, setup.points, "mesh_one_draw", options);
    setenv("HOLO_VULKAN_MESH_DRAW_DISKS", "7", 1);
    ComparePreparations(*host, *device, setup.points, "mesh_draws_of_7", options);
    setenv("HOLO_VULKAN_MESH_DRAW_DISKS", "0", 1);
    EXPECT_THROW(RunBackend(*device, setup.points, true, &options), InputError);
    unsetenv("HOLO_VULKAN_MESH_DRAW_DISKS");
}

INSTANTIATE_TEST_SUITE_P(Vulkan, VulkanMeshPreparedOnDevice,
                         ::testing::Values(Variant{"accurate", {}}, Variant{"inverse_r", {"hologram.inverse_r=true"}},
                                           Variant{"on_slm", {}, "slm"}, Variant{"two_planes", {}, "28"},
                                           Variant{"three_planes_linear", {"propagate.padding=\"linear\""}, "159"}),
                         [](const auto& info) { return std::string(info.param.name); });

// Bins longer than the sort's shared memory (4096 indices: sort.comp sorts those in place in
// the buffer): 5000 points of one channel within 5 pixels of the grid's centre, at a quarter of
// d_max (disk radii 25 to 35 pixels), so that the bin of the tile holding the centre, and of
// the tiles around it, holds all 5000; then the same points over the three channels, in the
// buffers of the first frames.
TEST(VulkanPrepareOnDevice, LongBinsSortInTheBuffer) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    const RunOptions options = Options(96, 64);
    const WrpLayout layout = ChooseWrpLayout(options);
    const std::array<Lut, kChannels> luts{Lut::Linear(), Lut::Linear(), Lut::Linear()};
    TestPoints t;
    testing::Lcg random(17);
    const double p = options.slm.pitch;
    for (int n = 0; n < 5000; ++n) {
        const double x = (random.Uniform() - 0.5) * 10 * p, y = (random.Uniform() - 0.5) * 10 * p;
        t.points.push_back(x, y, options.hologram.dMax * 0.25, float(0.5 + random.Uniform()),
                           float(6.283185307179586 * random.Uniform()), 0);
        t.masks.push_back(kAllSegments);
    }
    std::unique_ptr<FrameBackend> host = VulkanBackendPreparedOn("host", options, layout, luts);
    std::unique_ptr<FrameBackend> device = VulkanBackendPreparedOn("gpu", options, layout, luts);
    host->UsePlanes(PaperPlanes());
    device->UsePlanes(PaperPlanes());
    // Every disk reaches at least the 3 x 3 tiles around the centre's (48 x 48 pixels, all within
    // 24 + 7 pixels of any centre).
    EXPECT_GE(RunBackend(*device, t, false).kernel.diskTiles, 9u * 5000u);
    ComparePreparations(*host, *device, t, "long_bins", options);
    for (std::size_t i = 0; i < t.points.size(); ++i) t.points.channel[i] = uint8_t(i % kChannels);
    ComparePreparations(*host, *device, t, "long_bins_rgb", options);
}

// The joined preparation (docs/gpu.md "Preparation on the device"): the first frame on its
// planes prepares in its own submission and sizes the tile bins (splat_prepare_waits 1); the
// next ones record the preparation into the frame's command buffer and wait for nothing before
// the splat (0). A frame whose bins outgrow their buffer (HOLO_VULKAN_BIN_CAPACITY bounds them
// here to 1000 of the frame's 45,000 and more) is recorded again from the scan on, grown
// (splat_recorded_again 1); a frame that accumulates prepares in its own submission (it would
// otherwise be added twice). Every one of them gives the host preparation's fields, colour
// balance and kernel figures (ComparePreparations: the same bits on lavapipe).
TEST(VulkanPrepareOnDevice, JoinedPreparationAndFramesRecordedAgain) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    const RunOptions options = Options(96, 64);
    const WrpLayout layout = ChooseWrpLayout(options);
    const std::array<Lut, kChannels> luts{Lut::Linear(), Lut::Linear(), Lut::Linear()};
    TestPoints t;
    testing::Lcg random(23);
    const double p = options.slm.pitch;
    for (int n = 0; n < 5000; ++n) {
        const double x = (random.Uniform() - 0.5) * 60 * p, y = (random.Uniform() - 0.5) * 40 * p;
        t.points.push_back(x, y, options.hologram.dMax * (0.1 + 0.2 * random.Uniform()),
                           float(0.5 + random.Uniform()), float(6.283185307179586 * random.Uniform()),
                           uint8_t(n % kChannels));
        t.masks.push_back(uint16_t(random.Uniform() < 0.2 ? 0x0FF0 : kAllSegments));
    }
    std::unique_ptr<FrameBackend> host = VulkanBackendPreparedOn("host", options, layout, luts);
    std::unique_ptr<FrameBackend> device = VulkanBackendPreparedOn("gpu", options, layout, luts);
    host->UsePlanes(PaperPlanes());
    device->UsePlanes(PaperPlanes());
    const auto counter = [](const Frame& f, const char* name) {
        const auto at = f.stats.counters.find(name);
        return at == f.stats.counters.end() ? int64_t(-1) : at->second;
    };
    const Frame first = RunBackend(*device, t, true, &options);
    EXPECT_EQ(counter(first, "splat_prepare_waits"), 1);
    EXPECT_GE(first.kernel.diskTiles, 45000u);
    const Frame joined = RunBackend(*device, t, true, &options);
    EXPECT_EQ(counter(joined, "splat_prepare_waits"), 0);
    EXPECT_EQ(counter(joined, "splat_recorded_again"), -1);
    EXPECT_EQ(joined.kernel.diskTiles, first.kernel.diskTiles);
    ComparePreparations(*host, *device, t, "joined", options);
    {
        setenv("HOLO_VULKAN_BIN_CAPACITY", "1000", 1);
        const Frame again = RunBackend(*device, t, true, &options);
        EXPECT_EQ(counter(again, "splat_prepare_waits"), 0);
        EXPECT_EQ(counter(again, "splat_recorded_again"), 1);
        EXPECT_EQ(again.kernel.diskTiles, first.kernel.diskTiles);
        EXPECT_EQ(again.kernel.fragments, first.kernel.fragments);
        ComparePreparations(*host, *device, t, "recorded_again", options);
        setenv("HOLO_VULKAN_BIN_CAPACITY", "x", 1);
        EXPECT_THROW(RunBackend(*device, t, true, &options), InputError);
        unsetenv("HOLO_VULKAN_BIN_CAPACITY");
    }
    // Accumulated: its own submission, then the same fields as the host's accumulation.
    Frame accumulated[2];
    FrameBackend* backends[2] = {host.get(), device.get()};
    for (int b = 0; b < 2; ++b) {
        backends[b]->NextSplatAccumulates();
        backends[b]->Splat(t.points, t.masks.data(), accumulated[b].kernel);
        backends[b]->Accumulate(true);
        backends[b]->Propagate();
        backends[b]->Encode(accumulated[b].levels, &accumulated[b].fields, accumulated[b].stats);
    }
    EXPECT_EQ(counter(accumulated[1], "splat_prepare_waits"), 1);
    for (int c = 0; c < kChannels; ++c) {
        const double error = RelativeL2(accumulated[1].fields[c], accumulated[0].fields[c]);
        EXPECT_LE(error, VulkanDeviceIsCpu() ? 0.0 : 1e-4) << "accumulated channel " << c;
    }
}

// `holo render --backend vulkan` with HOLO_VULKAN_PREPARE=gpu and =host: the same phase maps
// (byte for byte on lavapipe; within one step for 99% of pixels anywhere), timings.json names
// where the preparation ran and has its device time and how often the host waited for it; an
// unknown value is an input error.
TEST(VulkanCli, RenderPreparedOnTheDeviceAndTheHost) {
    HOLO_REQUIRE_DEVICE_PREPARE();
    const std::filesystem::path root = testing::TestTempRoot() / "vulkan_prepare";
    std::filesystem::remove_all(root);
    const std::string args = "render --backend vulkan --set slm.width=96 --set slm.height=64 --set hologram.wrp=2 "
                             "--set render.rays=cpu --points 3000 --frames 2";
    for (const char* where : {"gpu", "host"}) {
        const testing::CommandRun run = testing::RunCommand(
            fmt::format("HOLO_VULKAN_PREPARE={} {} {} --out {}", where, HOLO_BINARY, args, (root / where).string()));
        ASSERT_EQ(run.status, 0) << run.out;
    }
    const std::string timings = testing::ReadText((root / "gpu" / "timings.json").string());
    EXPECT_NE(timings.find("\"gpu_prepare\""), std::string::npos) << timings;
    EXPECT_NE(timings.find("\"splat_prepare\""), std::string::npos) << timings;
    EXPECT_NE(testing::ReadText((root / "host" / "timings.json").string()).find("\"splat_prepare\": \"cpu\""),
              std::string::npos);
    // One wait for the preparation over the two frames: the first's (the second joins its frame).
    EXPECT_NE(timings.find("\"splat_prepare_waits\": 1,"), std::string::npos) << timings;
    for (const char* frame : {"000", "001"})
        for (const char* channel : {"r", "g", "b"}) {
            const std::string png = fmt::format("phase_{}_{}.png", channel, frame);
            const Image a = ReadPng((root / "gpu" / png).string()), b = ReadPng((root / "host" / png).string());
            EXPECT_GE(WithinOneLevel(a.data8, b.data8), 0.99) << png;
            if (VulkanDeviceIsCpu()) {
                EXPECT_EQ(a.data8, b.data8) << png;
            }
        }
    const testing::CommandRun bad = testing::RunCommand(
        fmt::format("HOLO_VULKAN_PREPARE=cuda {} {} --out {}", HOLO_BINARY, args, (root / "bad").string()));
    EXPECT_EQ(bad.status, 2) << bad.out;
    EXPECT_NE(bad.out.find("HOLO_VULKAN_PREPARE"), std::string::npos) << bad.out;
}

// A frame whose buffers a device cannot span (HOLO_VULKAN_MAX_BUFFER_BYTES rehearses a
// smaller maxStorageBufferRange): exit 2 and one line naming the limit, what needs the bytes
// and what to change, no phase map written; 4096 bytes refuse the recording planes (4.3 MB at
// 64 x 36 with the guard band and the linear padding), 5 MB the 50000 prepared disks (6.4 MB)
// with either preparation. A bad value of the variable (not a positive integer) is one line
// naming it, the GPU's rays included (render.rays = "auto" does not fall back over it).
TEST(VulkanCli, FrameBeyondTheBufferRangeIsAnInputError) {
    HOLO_REQUIRE_VULKAN();
    const std::filesystem::path root = testing::TestTempRoot() / "vulkan_buffer_range";
    std::filesystem::remove_all(root);
    struct Case {
        const char* prepare;
        const char* bytes;
        int points;
        const char* what;
    };
    for (const Case& c : {Case{"host", "4096", 300, "the recording planes"}, Case{"gpu", "5000000", 50000, "prepared disks"},
                          Case{"host", "5000000", 50000, "prepared disks"}}) {
        if (std::string(c.prepare) == "gpu" && !VulkanDevicePrepareProblem().empty()) continue;
        const std::filesystem::path out = root / fmt::format("{}-{}", c.prepare, c.bytes);
        const testing::CommandRun run = testing::RunCommand(fmt::format(
            "HOLO_VULKAN_PREPARE={} HOLO_VULKAN_MAX_BUFFER_BYTES={} {} render --backend vulkan --set slm.width=64 "
            "--set slm.height=36 --set render.rays=cpu --points {} --out {}",
            c.prepare, c.bytes, HOLO_BINARY, c.points, out.string()));
        EXPECT_EQ(run.status, 2) << run.out;
        EXPECT_NE(run.out.find("maxStorageBufferRange"), std::string::npos) << run.out;
        EXPECT_NE(run.out.find(c.what), std::string::npos) << run.out;
        EXPECT_NE(run.out.find("hologram.wrp"), std::string::npos) << run.out;
        EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
        EXPECT_FALSE(std::filesystem::exists(out / "phase_r_000.png"));
    }
    for (const char* value : {"lots", "-1", "0", "4k"}) {
        const testing::CommandRun bad = testing::RunCommand(
            fmt::format("HOLO_VULKAN_MAX_BUFFER_BYTES={} {} render --backend vulkan --points 30 --out {}", value,
                        HOLO_BINARY, (root / "bad").string()));
        EXPECT_EQ(bad.status, 2) << bad.out;
        EXPECT_NE(bad.out.find("HOLO_VULKAN_MAX_BUFFER_BYTES"), std::string::npos) << bad.out;
        EXPECT_EQ(std::count(bad.out.begin(), bad.out.end(), '\n'), 1) << bad.out;
    }
}

// `holo render --set render.splat=mesh`: where the device has mesh shaders, the run succeeds
// and timings.json has the device's splat time; where it has not, exit status 2 and one line
// naming render.splat (so this test passes on both kinds of device and says which it saw).
TEST(VulkanCli, RenderWithTheMeshSplat) {
    HOLO_REQUIRE_VULKAN();
    const std::filesystem::path root = testing::TestTempRoot() / "vulkan_mesh_render";
    std::filesystem::remove_all(root);
    const testing::CommandRun run = testing::RunHolo(fmt::format(
        "render --set slm.width=160 --set slm.height=90 --set hologram.wrp=paper --set render.splat=mesh "
        "--points 500 --backend vulkan --out {}",
        root.string()));
    const std::string problem = VulkanMeshProblem();
    fmt::print("mesh splat on this device: {}\n", problem.empty() ? "available" : problem);
    if (problem.empty()) {
        ASSERT_EQ(run.status, 0) << run.out;
        EXPECT_NE(testing::ReadText((root / "timings.json").string()).find("\"gpu_splat\""), std::string::npos);
    } else {
        EXPECT_EQ(run.status, 2) << run.out;
        EXPECT_NE(run.out.find("render.splat"), std::string::npos) << run.out;
    }
}

// Bad input: an unknown splat path names the key; exit status 2.
TEST(VulkanCli, UnknownSplatIsAnInputError) {
    const testing::CommandRun run = testing::RunHolo("render --set render.splat=triangles --out /nonexistent/x");
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find("render.splat"), std::string::npos) << run.out;
}

// ---- The disk caches (docs/gpu.md "Caches on disk"): `holo render --backend vulkan` at
// 64 x 36, 300 points, in processes of their own so that each makes its own context.

// The counter `name` of a run's timings.json, -1 when absent.
int64_t TimingsCounter(const std::filesystem::path& out, const std::string& name) {
    const std::string timings = testing::ReadText((out / "timings.json").string());
    const std::size_t at = timings.find("\"" + name + "\": ");
    if (at == std::string::npos) return -1;
    return std::stoll(timings.substr(at + name.size() + 4));
}

constexpr const char* kCachesOn = "";
constexpr const char* kCachesOff = "HOLO_VULKAN_NO_DISK_CACHE=1";

// Renders into `out` with `cacheDir` as HOLO_CACHE_DIR, `environment` (kCachesOn, kCachesOff,
// HOLO_VULKAN_CACHE_BYTES=N) and more `arguments`; the phase PNGs and saved fields, byte for
// byte, in one string.
std::string RenderWithCache(const std::filesystem::path& cacheDir, const std::filesystem::path& out,
                            const std::string& environment, const std::string& arguments = "") {
    const testing::CommandRun run = testing::RunCommand(fmt::format(
        "HOLO_CACHE_DIR={} {} {} render --backend vulkan --set slm.width=64 --set slm.height=36 --points 300 "
        "--save-field --out {} {}",
        cacheDir.string(), environment, HOLO_BINARY, out.string(), arguments));
    EXPECT_EQ(run.status, 0) << run.out;
    std::string bytes;
    for (const char* channel : {"r", "g", "b"})
        for (const char* kind : {"phase_{}_000.png", "field_{}_000.npy"}) {
            const std::string text = testing::ReadText((out / fmt::format(fmt::runtime(kind), channel)).string());
            EXPECT_FALSE(text.empty()) << kind << " " << channel;
            bytes += text;
        }
    return bytes;
}

// The cache files of `stem` ("pipelines", "vkfft") under <cacheDir>/vulkan.
std::vector<std::filesystem::path> CacheFiles(const std::filesystem::path& cacheDir, const std::string& stem) {
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(cacheDir / "vulkan", ec))
        if (entry.path().filename().string().rfind(stem + "-", 0) == 0 && entry.path().extension() == ".hvc")
            files.push_back(entry.path());
    return files;
}

// Writes a 1 MiB file `name` into <cacheDir>/vulkan, last used an hour ago.
void WriteStaleFile(const std::filesystem::path& cacheDir, const std::string& name) {
    std::filesystem::create_directories(cacheDir / "vulkan");
    testing::WriteText((cacheDir / "vulkan" / name).string(), std::string(std::size_t(1) << 20, 'x'));
    std::filesystem::last_write_time(cacheDir / "vulkan" / name,
                                     std::filesystem::file_time_type::clock::now() - std::chrono::hours(1));
}

std::string CacheDirKey(const std::filesystem::path& cacheDir) {
    return "--set propagate.cache_dir=" + cacheDir.string();
}

// The run into `first` found `cacheDir`'s Vulkan folder empty, compiled its plans and wrote
// the pipeline cache and the plans' kernels there; the run into `second` loaded both.
void ExpectWrittenThenLoaded(const std::filesystem::path& cacheDir, const std::filesystem::path& first,
                             const std::filesystem::path& second) {
    EXPECT_EQ(CacheFiles(cacheDir, "pipelines").size(), 1u);
    EXPECT_GE(CacheFiles(cacheDir, "vkfft").size(), 1u);
    EXPECT_EQ(TimingsCounter(first, "vkfft_plans_loaded"), 0);
    EXPECT_GE(TimingsCounter(first, "vkfft_plans_compiled"), 1);
    EXPECT_EQ(TimingsCounter(first, "vulkan_pipeline_cache_loaded_bytes"), 0);
    EXPECT_GE(TimingsCounter(second, "vkfft_plans_loaded"), 1);
    EXPECT_EQ(TimingsCounter(second, "vkfft_plans_compiled"), 0);
    EXPECT_GT(TimingsCounter(second, "vulkan_pipeline_cache_loaded_bytes"), 0);
}

// Two runs on an empty cache folder and one with the caches off: the same phase maps and
// fields to the byte; the first run compiles its VkFFT plans and writes the pipeline cache and
// the plans' kernels, the second loads both, the run with the caches off writes nothing.
TEST(VulkanCache, SecondRunLoadsFromTheDiskCache) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path cache = dir.Path() / "cache", offCache = dir.Path() / "off-cache";
    const std::string off = RenderWithCache(offCache, dir.Path() / "off", kCachesOff);
    const std::string first = RenderWithCache(cache, dir.Path() / "first", kCachesOn);
    const std::string second = RenderWithCache(cache, dir.Path() / "second", kCachesOn);
    EXPECT_TRUE(first == off) << "first run with the cache differs from the run without";
    EXPECT_TRUE(second == off) << "run from the cache differs from the run without";
    EXPECT_TRUE(CacheFiles(offCache, "pipelines").empty());
    EXPECT_TRUE(CacheFiles(offCache, "vkfft").empty());
    EXPECT_EQ(TimingsCounter(dir.Path() / "off", "vkfft_plans_loaded"), 0);
    EXPECT_EQ(TimingsCounter(dir.Path() / "off", "vulkan_pipeline_cache_loaded_bytes"), 0);
    ExpectWrittenThenLoaded(cache, dir.Path() / "first", dir.Path() / "second");
}

// Damaged cache files (a byte flipped in a VkFFT plan's kernels, the pipeline cache cut short,
// a plan's file emptied) are ignored: the run plans anew, makes the same bytes as a run with
// the caches off, and rewrites the files, which the run after it loads. Then a plan's file and
// the pipeline cache's swapped (whole, valid files for another key): ignored as well.
TEST(VulkanCache, DamagedFilesAreIgnoredAndRewritten) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path cache = dir.Path() / "cache";
    const std::string off = RenderWithCache(dir.Path() / "off-cache", dir.Path() / "off", kCachesOff);
    RenderWithCache(cache, dir.Path() / "first", kCachesOn);
    const std::vector<std::filesystem::path> plans = CacheFiles(cache, "vkfft"), pipelines = CacheFiles(cache, "pipelines");
    ASSERT_GE(plans.size(), 1u);
    ASSERT_EQ(pipelines.size(), 1u);
    for (std::size_t p = 0; p < plans.size(); ++p) {
        std::string bytes = testing::ReadText(plans[p].string());
        ASSERT_GT(bytes.size(), 100u);
        if (p % 2 == 0)
            bytes[bytes.size() / 2] ^= 0x10;
        else
            bytes.clear();
        testing::WriteText(plans[p].string(), bytes);
    }
    std::filesystem::resize_file(pipelines[0], std::filesystem::file_size(pipelines[0]) / 2);
    const std::string damaged = RenderWithCache(cache, dir.Path() / "damaged", kCachesOn);
    EXPECT_TRUE(damaged == off) << "run on damaged cache files differs from the run without the caches";
    EXPECT_EQ(TimingsCounter(dir.Path() / "damaged", "vkfft_plans_loaded"), 0);
    EXPECT_EQ(TimingsCounter(dir.Path() / "damaged", "vulkan_pipeline_cache_loaded_bytes"), 0);
    const std::string again = RenderWithCache(cache, dir.Path() / "again", kCachesOn);
    EXPECT_TRUE(again == off) << "run on the rewritten cache files differs from the run without the caches";
    EXPECT_EQ(TimingsCounter(dir.Path() / "again", "vkfft_plans_loaded"), int64_t(plans.size()));
    EXPECT_GT(TimingsCounter(dir.Path() / "again", "vulkan_pipeline_cache_loaded_bytes"), 0);
    // Whole files under each other's names (valid checksums, foreign keys) are ignored too.
    const std::string plan = testing::ReadText(plans[0].string()), pipeline = testing::ReadText(pipelines[0].string());
    testing::WriteText(plans[0].string(), pipeline);
    testing::WriteText(pipelines[0].string(), plan);
    const std::string swapped = RenderWithCache(cache, dir.Path() / "swapped", kCachesOn);
    EXPECT_TRUE(swapped == off) << "run on swapped cache files differs from the run without the caches";
    EXPECT_EQ(TimingsCounter(dir.Path() / "swapped", "vkfft_plans_loaded"), 0);
    EXPECT_EQ(TimingsCounter(dir.Path() / "swapped", "vulkan_pipeline_cache_loaded_bytes"), 0);
}

// A run with HOLO_VULKAN_CACHE_BYTES = 1 MB on a cache folder that holds three older 1 MiB
// .hvc files and a 1 MiB file of another kind: the old .hvc files are removed (any one of them
// would go over the budget beside the run's own files), the other file stays, the run's own
// pipeline cache and plans are kept.
TEST(VulkanCache, RunTrimsTheFolderToTheBudget) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path cache = dir.Path() / "cache", folder = cache / "vulkan";
    for (const char* name : {"stale-0.hvc", "stale-1.hvc", "stale-2.hvc", "notes.txt"})
        WriteStaleFile(cache, name);
    RenderWithCache(cache, dir.Path() / "trimmed", "HOLO_VULKAN_CACHE_BYTES=1000000");
    std::vector<std::string> left;
    std::uintmax_t bytes = 0;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
        left.push_back(entry.path().filename().string());
        if (entry.path().extension() == ".hvc") bytes += entry.file_size();
    }
    const std::vector<std::filesystem::path> plans = CacheFiles(cache, "vkfft");
    const std::vector<std::filesystem::path> pipelines = CacheFiles(cache, "pipelines");
    EXPECT_EQ(pipelines.size(), 1u);
    EXPECT_GE(plans.size(), 1u);
    EXPECT_EQ(left.size(), 1 + plans.size() + pipelines.size()) << fmt::format("{}", fmt::join(left, " "));
    EXPECT_NE(std::find(left.begin(), left.end(), "notes.txt"), left.end());
    for (const char* name : {"stale-0.hvc", "stale-1.hvc", "stale-2.hvc"})
        EXPECT_EQ(std::find(left.begin(), left.end(), name), left.end()) << name;
    EXPECT_LE(bytes, 1000000u);
    fmt::print("left in the folder: {} ({} bytes of .hvc files)\n", fmt::join(left, " "), bytes);
}

// propagate.cache_dir moves both caches, HOLO_CACHE_DIR naming the default root: the first run
// with the key writes the pipeline cache and the plans' kernels to <key>/vulkan and none to the
// default's, trims <key>/vulkan to HOLO_VULKAN_CACHE_BYTES (its stale 1 MiB file goes, the
// default folder's stays), and the run after it loads both from there; the same bytes as a run
// without the key.
TEST(VulkanCache, CacheDirKeyMovesTheFiles) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path defaultRoot = dir.Path() / "default", chosen = dir.Path() / "chosen";
    const std::string plain = RenderWithCache(dir.Path() / "plain", dir.Path() / "plain-out", kCachesOn);
    WriteStaleFile(defaultRoot, "stale.hvc");
    WriteStaleFile(chosen, "stale.hvc");
    const std::string first = RenderWithCache(defaultRoot, dir.Path() / "first",
                                              "HOLO_VULKAN_CACHE_BYTES=1000000", CacheDirKey(chosen));
    const std::string second =
        RenderWithCache(defaultRoot, dir.Path() / "second", kCachesOn, CacheDirKey(chosen));
    EXPECT_TRUE(first == plain) << "first run with propagate.cache_dir differs from the run without";
    EXPECT_TRUE(second == plain) << "run from propagate.cache_dir's cache differs from the run without";
    ExpectWrittenThenLoaded(chosen, dir.Path() / "first", dir.Path() / "second");
    EXPECT_TRUE(CacheFiles(defaultRoot, "pipelines").empty());
    EXPECT_TRUE(CacheFiles(defaultRoot, "vkfft").empty());
    EXPECT_FALSE(std::filesystem::exists(chosen / "vulkan" / "stale.hvc"));
    EXPECT_TRUE(std::filesystem::exists(defaultRoot / "vulkan" / "stale.hvc"));
}

// With the key, HOLO_VULKAN_NO_DISK_CACHE=1 still writes no Vulkan file; a key under which no
// folder can be made (a regular file) is, as for the transfer cache, a run without the disk
// caches: exit status 0, the same bytes, nothing in the default root either.
TEST(VulkanCache, CacheDirKeyOffOrUnwritable) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path defaultRoot = dir.Path() / "default", chosen = dir.Path() / "chosen";
    const std::filesystem::path file = dir.Path() / "a-file";
    testing::WriteText(file.string(), "not a folder");
    const std::string plain = RenderWithCache(dir.Path() / "plain", dir.Path() / "plain-out", kCachesOff);
    const std::string off = RenderWithCache(defaultRoot, dir.Path() / "off", kCachesOff, CacheDirKey(chosen));
    const std::string unwritable =
        RenderWithCache(defaultRoot, dir.Path() / "file", kCachesOn, CacheDirKey(file));
    EXPECT_TRUE(off == plain)
        << "run with the caches off and propagate.cache_dir differs from the run without";
    EXPECT_TRUE(unwritable == plain)
        << "run with propagate.cache_dir naming a file differs from the run without";
    EXPECT_FALSE(std::filesystem::exists(chosen / "vulkan"));
    EXPECT_FALSE(std::filesystem::exists(defaultRoot / "vulkan"));
}

// One frame at 64 x 36 on the Vulkan backend in this process, `cacheDir` its
// propagate.cache_dir; the frame's counters.
std::map<std::string, int64_t> RenderInProcess(const std::filesystem::path& cacheDir) {
    RunOptions options = Options(64, 36,
                                 {"render.points=300", "hologram.wrp=\"paper\"", "render.rays=\"cpu\"",
                                  fmt::format("propagate.cache_dir=\"{}\"", cacheDir.string())});
    options.render.backend = RenderBackend::Vulkan;
    FrameRenderer renderer(options, MakePointSource(options, ""));
    return renderer.Render(0, false).stats.counters;
}

// Two frame renderers in one process with two values of the key: each keeps VkFFT's kernels in
// its own folder; the pipeline cache, one per process, stays where the first value that reached
// the device put it (here the default root's, set first), so neither folder gets it.
TEST(VulkanCache, ThePipelineCacheStaysWithTheFirstCacheDir) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedEnvironment cachesOn("HOLO_VULKAN_NO_DISK_CACHE", nullptr);
    SetVulkanCacheRoot("");  // what a run without the key does, if no earlier test's run did
    const testing::ScopedTempDir dir;
    for (const char* name : {"first", "second"}) {
        RenderInProcess(dir.Path() / name);
        EXPECT_GE(CacheFiles(dir.Path() / name, "vkfft").size(), 1u) << name;
        EXPECT_TRUE(CacheFiles(dir.Path() / name, "pipelines").empty()) << name;
    }
}

// A context made before any run's options (VulkanProblem(), as a program that checks for a
// device first does): the first renderer's propagate.cache_dir loads its folder's pipeline file
// into it, and nothing goes to HOLO_CACHE_DIR's folder. In a process of
// its own (a death test's child runs this test alone), so that no earlier test has pointed the
// context anywhere: there HOLO_REQUIRE_VULKAN makes the context, with the parent's HOLO_CACHE_DIR.
TEST(VulkanCache, AContextMadeBeforeTheOptionsLoadsTheFirstCacheDir) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const std::filesystem::path defaultRoot = dir.Path() / "default", chosen = dir.Path() / "chosen";
    RenderWithCache(defaultRoot, dir.Path() / "out", kCachesOn, CacheDirKey(chosen));
    ASSERT_EQ(CacheFiles(chosen, "pipelines").size(), 1u);
    const testing::ScopedEnvironment defaultFolder("HOLO_CACHE_DIR", defaultRoot.c_str());
    const testing::ScopedEnvironment cachesOn("HOLO_VULKAN_NO_DISK_CACHE", nullptr);
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_EXIT(
        {
            const int64_t loaded = RenderInProcess(chosen)["vulkan_pipeline_cache_loaded_bytes"];
            std::filesystem::remove_all(dir.Path());  // the child's own folder: _Exit runs no destructor
            std::_Exit(loaded > 0 ? 0 : 1);
        },
        ::testing::ExitedWithCode(0), "");
    EXPECT_FALSE(std::filesystem::exists(defaultRoot / "vulkan"));
}

// HOLO_VULKAN_CACHE_BYTES that is not a non-negative integer: exit status 2 and one line
// naming the variable.
TEST(VulkanCache, BadBudgetIsAnInputError) {
    HOLO_REQUIRE_VULKAN();
    const testing::ScopedTempDir dir;
    const testing::CommandRun run = testing::RunCommand(
        fmt::format("HOLO_CACHE_DIR={} HOLO_VULKAN_CACHE_BYTES=256MiB {} render --backend vulkan --set slm.width=64 "
                    "--set slm.height=36 --points 300 --out {}",
                    (dir.Path() / "cache").string(), HOLO_BINARY, (dir.Path() / "out").string()));
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find("HOLO_VULKAN_CACHE_BYTES = \"256MiB\": expected a byte count"), std::string::npos)
        << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
}

}  // namespace
}  // namespace holo
