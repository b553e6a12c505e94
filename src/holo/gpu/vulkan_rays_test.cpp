// The GPU's occlusion rays (render.rays, docs/gpu.md "Rays") against the CPU's Embree on the
// same scene, points and seed: the masks of visible segments, segment by segment. Small
// sizes, for lavapipe in CI. Where no device with ray tracing is present (or holo was built
// without HOLO_VULKAN) every test says so and is skipped.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <filesystem>

#include "holo/gpu/device_rays.h"
#include "holo/gpu/gpu_test_support.h"
#include "holo/io/test_support.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/sources.h"
#include "holo/project/pipeline.h"
#include "holo/scene/test_scenes.h"
#include "holo/util/config.h"

namespace holo {
namespace {

using testing::OcclusionSettingsFor;
using testing::SmallRunOptions;


#define HOLO_REQUIRE_GPU_RAYS(scene, rays)                               \
    HOLO_SKIP_UNDER_ASAN();                                              \
    std::string why;                                                     \
    std::unique_ptr<DeviceRays> rays = MakeDeviceRays(scene, why);       \
    if (!rays) GTEST_SKIP() << "no GPU rays: " << why

// Segments on which two sets of masks agree, out of 16 per point.
double SegmentAgreement(const std::vector<uint16_t>& a, const std::vector<uint16_t>& b) {
    EXPECT_EQ(a.size(), b.size());
    uint64_t differ = 0;
    for (std::size_t i = 0; i < a.size(); ++i) differ += uint64_t(std::popcount(uint16_t(a[i] ^ b[i])));
    return 1.0 - double(differ) / double(16 * a.size());
}


// The demo scene's points and those of the Figure 6 rectangles (raycast, 4000 samples: 64000
// rays a frame), two frames each: the same segments culled by both for at least 99.9% of
// segments, and culled segments present, so that the test sees occluders and own-surface
// culls, not an empty sky (the demo culls 1.3% of its segments: a GPU that culled nothing
// would agree on 98.7% only).
void ExpectMasksMatchTheCpu(const PointPipeline& pipeline, const RunOptions& o, double minCulled) {
    HOLO_REQUIRE_GPU_RAYS(pipeline.GetScene(), occlusion);
    FramePoints frame;
    for (int f = 0; f < 2; ++f) {
        pipeline.Frame(f, frame);
        const OcclusionSettings settings = OcclusionSettingsFor(o, pipeline, uint64_t(f));
        std::vector<uint16_t> cpu, gpu;
        const OcclusionStats reference = ComputeSegmentMasks(pipeline.Tracer(), frame.camera, frame.scene,
                                                             frame.hologram.channel.data(), settings, cpu);
        Stats stats;
        const OcclusionStats test = occlusion->SegmentMasks(
            frame.camera, frame.scene, frame.hologram.channel.data(), settings, gpu, &stats);
        const double agreement = SegmentAgreement(gpu, cpu);
        const double culled = double(reference.segmentsCulled) / double(reference.rays);
        fmt::print(
            "{} frame {}: {} points, {} rays, culled {:.4f} (CPU) {:.4f} (GPU), segments agreeing {:.6f}, "
            "gpu_occlusion {:.1f} ms on {}\n",
            pipeline.GetScene().source, f, frame.scene.size(), test.rays, culled,
            double(test.segmentsCulled) / double(test.rays), agreement, stats.milliseconds["gpu_occlusion"],
            occlusion->DeviceName());
        EXPECT_EQ(test.rays, reference.rays);
        EXPECT_GE(agreement, 0.999);
        EXPECT_GT(culled, minCulled);
        EXPECT_EQ(stats.milliseconds.count("gpu_occlusion"), 1u);
    }
}

TEST(VulkanRays, OcclusionMasksMatchTheCpuOnTheDemo) {
    const RunOptions o = SmallRunOptions({"render.points=4000"});
    ExpectMasksMatchTheCpu(PointPipeline(o), o, 0.01);
}

TEST(VulkanRays, OcclusionMasksMatchTheCpuOnTheHiddenGap) {
    const RunOptions o = SmallRunOptions({"render.points=4000"});
    ExpectMasksMatchTheCpu(PointPipeline(testing::HiddenGapScene(), o), o, 0.01);
}

// The occlusion rays cast with ray queries from a compute kernel (occlude.comp,
// HOLO_VULKAN_RAY_QUERY=1) against the ray-tracing pipeline's (occlusion.rgen) and the CPU's:
// the same rays, so the same masks for at least 99.9% of segments (measured on lavapipe:
// identical to the pipeline's, 0.99998 against Embree's). Skipped where the device has no
// ray queries.
TEST(VulkanRays, RayQueriesCastTheSameOcclusionRays) {
    const RunOptions o = SmallRunOptions({"render.points=4000"});
    const PointPipeline pipeline(o);
    HOLO_REQUIRE_GPU_RAYS(pipeline.GetScene(), traced);
    ASSERT_EQ(traced->OcclusionPath(), "ray-tracing pipeline");
    setenv("HOLO_VULKAN_RAY_QUERY", "1", 1);
    std::unique_ptr<DeviceRays> queried = MakeDeviceRays(pipeline.GetScene(), why);
    unsetenv("HOLO_VULKAN_RAY_QUERY");
    ASSERT_TRUE(queried) << why;
    if (queried->OcclusionPath() != "ray queries")
        GTEST_SKIP() << "no ray queries on " << queried->DeviceName() << ": " << queried->OcclusionPath();
    FramePoints frame;
    for (int f = 0; f < 2; ++f) {
        pipeline.Frame(f, frame);
        const OcclusionSettings settings = OcclusionSettingsFor(o, pipeline, uint64_t(f));
        std::vector<uint16_t> cpu, pipelineMasks, queryMasks;
        ComputeSegmentMasks(pipeline.Tracer(), frame.camera, frame.scene, frame.hologram.channel.data(), settings, cpu);
        Stats pipelineStats, queryStats;
        const OcclusionStats a = traced->SegmentMasks(frame.camera, frame.scene, frame.hologram.channel.data(),
                                                      settings, pipelineMasks, &pipelineStats);
        const OcclusionStats b = queried->SegmentMasks(frame.camera, frame.scene, frame.hologram.channel.data(),
                                                       settings, queryMasks, &queryStats);
        const double same = SegmentAgreement(queryMasks, pipelineMasks), cpuSame = SegmentAgreement(queryMasks, cpu);
        fmt::print("frame {}: {} rays; ray queries against the pipeline {:.6f}, against Embree {:.6f}; "
                   "gpu_occlusion {:.1f} ms (queries) {:.1f} ms (pipeline)\n",
                   f, b.rays, same, cpuSame, queryStats.milliseconds["gpu_occlusion"],
                   pipelineStats.milliseconds["gpu_occlusion"]);
        EXPECT_EQ(a.rays, b.rays);
        EXPECT_GE(same, 0.999);
        EXPECT_GE(cpuSame, 0.999);
        EXPECT_EQ(queryStats.milliseconds.count("gpu_occlusion"), 1u);
    }
}

// The diffuse shading's shadow rays on the GPU against shade/shade.cpp on Embree, on the
// points the CPU scattered and shaded (the demo's point light at the camera; the hidden-gap
// scene's directional light): radiance within 1e-5 of the brightest point's for at least
// 99.9% of points (a shadow ray that grazes an edge may decide otherwise), the same shadow
// rays cast.
void ExpectShadingMatchesTheCpu(const PointPipeline& pipeline) {
    HOLO_REQUIRE_GPU_RAYS(pipeline.GetScene(), rays);
    FramePoints frame;
    pipeline.Frame(0, frame);
    ScenePoints gpu = frame.scene, cpu = frame.scene;
    const ShadeStats reference = Shade(pipeline.Tracer(), pipeline.GetLighting(), cpu);
    Stats stats;
    const ShadeStats test = rays->Shade(pipeline.GetLighting(), gpu, &stats);
    float brightest = 0.0f;
    for (int c = 0; c < 3; ++c)
        for (float v : cpu.radiance[c]) brightest = std::max(brightest, v);
    std::size_t close = 0;
    double worst = 0.0;
    for (std::size_t p = 0; p < cpu.size(); ++p) {
        double error = 0.0;
        for (int c = 0; c < 3; ++c)
            error = std::max(error, double(std::abs(gpu.radiance[c][p] - cpu.radiance[c][p])) / brightest);
        close += error <= 1e-5;
        if (error <= 1e-5) worst = std::max(worst, error);
    }
    const double share = double(close) / double(cpu.size());
    fmt::print(
        "{}: {} points, {} shadow rays (CPU {}), radiance within 1e-5 for {:.6f} (largest such error "
        "{:.2g}), gpu_shade {:.1f} ms\n",
        pipeline.GetScene().source, cpu.size(), test.shadowRays, reference.shadowRays, share, worst,
        stats.milliseconds["gpu_shade"]);
    EXPECT_TRUE(gpu.shaded);
    EXPECT_GT(brightest, 0.0f);
    EXPECT_GE(share, 0.999);
    EXPECT_NEAR(double(test.shadowRays), double(reference.shadowRays), 1e-3 * double(reference.shadowRays));
    EXPECT_EQ(stats.milliseconds.count("gpu_shade"), 1u);
}

TEST(VulkanRays, ShadingMatchesTheCpuOnTheDemo) {
    const RunOptions o = SmallRunOptions({"render.points=4000"});
    ExpectShadingMatchesTheCpu(PointPipeline(o));
}

TEST(VulkanRays, ShadingMatchesTheCpuOnTheHiddenGap) {
    const RunOptions o = SmallRunOptions({"render.points=4000"});
    ExpectShadingMatchesTheCpu(PointPipeline(testing::HiddenGapScene(), o));
}

// Agreement of two projections of the same points: the share of points with the same
// channel and x, y, d' and disk radius within 1e-5 of the SLM's width in metres, amplitude
// within 1e-5 relative and phase within 1e-5 rad, and the largest such errors.
struct ProjectionAgreement {
    double share = 0, position = 0, amplitude = 0, phase = 0;  // position: of the SLM's width
};
ProjectionAgreement CompareProjections(const FramePoints& gpu, const FramePoints& cpu, double slmWidth) {
    EXPECT_EQ(gpu.size(), cpu.size());
    EXPECT_EQ(gpu.diskRadius.size(), cpu.diskRadius.size());
    ProjectionAgreement a;
    std::size_t close = 0;
    const HologramPoints &g = gpu.hologram, &c = cpu.hologram;
    for (std::size_t i = 0; i < std::min(gpu.size(), cpu.size()); ++i) {
        const double position =
            std::max({std::abs(g.x[i] - c.x[i]), std::abs(g.y[i] - c.y[i]), std::abs(g.depth[i] - c.depth[i]),
                      std::abs(gpu.diskRadius[i] - cpu.diskRadius[i])}) /
            slmWidth;
        const double amplitude = std::abs(double(g.amplitude[i]) - double(c.amplitude[i])) /
                                 std::max(double(c.amplitude[i]), 1e-30);
        const double phase = std::abs(double(g.phase[i]) - double(c.phase[i]));
        const bool same = g.channel[i] == c.channel[i] && position <= 1e-5 &&
                          (c.amplitude[i] == 0.0f ? g.amplitude[i] == 0.0f : amplitude <= 1e-5) &&
                          phase <= 1e-5;
        close += same;
        if (!same) continue;
        a.position = std::max(a.position, position);
        if (c.amplitude[i] > 0.0f) a.amplitude = std::max(a.amplitude, amplitude);
        a.phase = std::max(a.phase, phase);
    }
    a.share = cpu.size() ? double(close) / double(cpu.size()) : 0.0;
    return a;
}

// The projection on the GPU (DeviceRays::ShadeAndProject: project.comp on the shading's
// buffers) against AssignAndProject on the CPU, on the demo's 4000 raycast points, for each
// render.channel_select and render.point_phase. (1) The GPU shades and projects; the CPU
// projects the radiances the GPU's shading read back, so both project the same inputs.
// (2) The points come shaded by the CPU (the path of viewports:K), their radiances go up,
// and the GPU's projection is compared with the CPU's frame. Both: the same channel, x, y,
// d' and disk radius within 1e-5 of the SLM's width, amplitude within 1e-5 relative and
// phase within 1e-5 rad for at least 99.9% of points; gpu_project timed.
// Measured on lavapipe (llvmpipe, LLVM 15.0.6): 100% of the 4000 points in every case and
// frame, both ways; the largest errors are 0 in x, y, d', radius, amplitude and phase (the
// same double arithmetic, bit for bit there; the tolerances leave room for a GPU that fuses
// multiply-adds).
TEST(VulkanRays, ProjectionMatchesTheCpuOnTheDemo) {
    HOLO_SKIP_UNDER_ASAN();
    for (const char* select : {"importance", "even"})
        for (const char* phase : {"random", "zero"}) {
            const RunOptions o =
                SmallRunOptions({"render.points=4000", fmt::format("render.channel_select=\"{}\"", select),
                         fmt::format("render.point_phase=\"{}\"", phase), "render.rays=\"cpu\""});
            const PointPipeline pipeline(o);
            HOLO_REQUIRE_GPU_RAYS(pipeline.GetScene(), rays);
            const double slmWidth = o.slm.width * o.slm.pitch;
            for (int f = 0; f < 2; ++f) {
                const FramePoints cpu = pipeline.Frame(f);
                ASSERT_GT(cpu.size(), 1000u);
                const ProjectConstants constants = ProjectConstantsOf(o, f);
                // (1) Shaded and projected on the device.
                FramePoints gpu = cpu;
                gpu.scene.shaded = false;
                gpu.hologram = {};
                gpu.diskRadius.clear();
                Stats stats;
                rays->ShadeAndProject(pipeline.GetLighting(), gpu, constants, &stats, true, nullptr, false);
                EXPECT_TRUE(gpu.scene.shaded);
                FramePoints sameInputs = gpu;
                AssignAndProject(sameInputs, o);
                const ProjectionAgreement shaded = CompareProjections(gpu, sameInputs, slmWidth);
                // Not a vacuous comparison: the points spread over the SLM and take every channel.
                double widest = 0.0;
                for (double x : gpu.hologram.x) widest = std::max(widest, std::abs(x));
                EXPECT_GT(widest, 0.2 * slmWidth);
                for (uint8_t c = 0; c < kChannels; ++c)
                    EXPECT_NE(std::find(gpu.hologram.channel.begin(), gpu.hologram.channel.end(), c),
                              gpu.hologram.channel.end());
                // (2) Shaded on the host, projected on the device.
                FramePoints uploaded = cpu;
                uploaded.hologram = {};
                uploaded.diskRadius.clear();
                Stats uploadStats;
                rays->ShadeAndProject(pipeline.GetLighting(), uploaded, constants, &uploadStats, true, nullptr, false);
                const ProjectionAgreement host = CompareProjections(uploaded, cpu, slmWidth);
                fmt::print(
                    "channel_select {} point_phase {} frame {}: {} points; shaded on the GPU {:.6f} agree "
                    "(largest "
                    "errors: position {:.2g} of the SLM width, amplitude {:.2g}, phase {:.2g}); shaded on "
                    "the host "
                    "{:.6f} (position {:.2g}, amplitude {:.2g}, phase {:.2g}); gpu_project {:.2f} ms\n",
                    select, phase, f, cpu.size(), shaded.share, shaded.position, shaded.amplitude,
                    shaded.phase, host.share, host.position, host.amplitude, host.phase,
                    stats.milliseconds["gpu_project"]);
                EXPECT_GE(shaded.share, 0.999) << select << " " << phase;
                EXPECT_GE(host.share, 0.999) << select << " " << phase;
                EXPECT_EQ(stats.milliseconds.count("gpu_shade"), 1u);
                EXPECT_EQ(stats.milliseconds.count("gpu_project"), 1u);
                EXPECT_EQ(uploadStats.milliseconds.count("gpu_shade"), 0u);
                if (std::string(phase) == "zero") {
                    EXPECT_TRUE(std::all_of(gpu.hologram.phase.begin(), gpu.hologram.phase.end(),
                                            [](float v) { return v == 0.0f; }));
                }
            }
        }
}

// A scatterer with its primary rays made and traced on the GPU (render.rays = "gpu":
// raycast's image positions and lens points, gbuffer's and viewports:K's pixel grids, and
// viewports:K's dense shading) against the CPU's Embree on the demo scene with the same seed:
// the same number of points, and positions within 1e-5 of the scene's bounding diagonal with
// the same channels for at least 99.9% of them; the device's time reported as gpu_scatter.
// Measured on lavapipe (llvmpipe, LLVM 15.0.6): 100% of points agree for every case below;
// the largest position error is 9.4e-8 to 1.4e-7 of the diagonal (uniform 1.3e-7, stratified
// 1.4e-7, foveated 9.4e-8, foveated off-centre 1.1e-7, gbuffer 9.4e-8, viewports:2 1.4e-7):
// the last bits of the two triangle tests' barycentrics and of the two float cosines.
void ExpectPointsMatchTheCpu(const std::vector<std::string>& sets) {
    const std::string what = fmt::format("{}", fmt::join(sets, " "));
    std::vector<std::string> gpuSets = sets;
    gpuSets.push_back("render.rays=\"gpu\"");
    const RunOptions cpuOptions = SmallRunOptions(sets), gpuOptions = SmallRunOptions(gpuSets);
    const PointPipeline cpu(cpuOptions), gpu(gpuOptions);
    if (!gpu.GpuRays()) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    PointStats stats;
    const FramePoints a = gpu.Frame(0, &stats), b = cpu.Frame(0);
    ASSERT_EQ(a.scene.size(), b.scene.size()) << what;
    ASSERT_GT(a.scene.size(), 0u) << what;
    const double diagonal = cpu.GetScene().ComputeBounds().Diagonal();
    std::size_t close = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < a.scene.size(); ++i) {
        double d = 0.0;
        for (int k = 0; k < 3; ++k)
            d = std::max(d, double(std::abs(a.scene.position[k][i] - b.scene.position[k][i])));
        worst = std::max(worst, d / diagonal);
        close += d <= 1e-5 * diagonal && a.hologram.channel[i] == b.hologram.channel[i];
    }
    const double share = double(close) / double(a.scene.size());
    fmt::print(
        "{}: {} points, {:.6f} within 1e-5 of the diagonal with the same channel, largest error {:.2g}, "
        "gpu_scatter {:.1f} ms\n",
        what, a.scene.size(), share, worst, stats.gpuScatterMs);
    EXPECT_GE(share, 0.999) << what;
    EXPECT_GT(stats.gpuScatterMs, 0.0) << what;
}

TEST(VulkanRays, RaycastPointsMatchTheCpu) {
    HOLO_SKIP_UNDER_ASAN();
    for (const char* sampling : {"uniform", "stratified", "foveated"})
        ExpectPointsMatchTheCpu(
            {"render.points=4000", fmt::format("render.image_sampling=\"{}\"", sampling)});
}

// Foveated sampling off-centre with a steep falloff: most samples need the inverse CDF's far
// end and many are rejected at the borders (the ImageRejection stream).
TEST(VulkanRays, FoveatedPointsOffCentreMatchTheCpu) {
    HOLO_SKIP_UNDER_ASAN();
    ExpectPointsMatchTheCpu({"render.points=4000", "render.image_sampling=\"foveated\"",
                             "render.gaze=[0.8,-0.6]", "render.fovea_falloff=8.0"});
}

TEST(VulkanRays, GbufferAndViewportPointsMatchTheCpu) {
    HOLO_SKIP_UNDER_ASAN();
    ExpectPointsMatchTheCpu({"render.points=4000", "render.scatter=\"gbuffer\""});
    ExpectPointsMatchTheCpu(
        {"render.points=4000", "render.scatter=\"viewports:2\"", "render.gbuffer_scale=0.5"});
}

// A point behind the edge of an opaque half-plane (occlusion_test.cpp's geometry): exactly
// the segments on the half-plane's side of the aperture are hidden, whatever the jitter;
// and, after the scene moves (the same triangles, refitted), the CPU's answer on the moved
// scene.
TEST(VulkanRays, EdgeHidesItsSideOfTheApertureAndRefits) {
    Scene scene;
    const uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    testing::AddQuad(scene, -2, 2, -2, 2, -5, white);
    testing::AddQuad(scene, 0, 2, -2, 2, -1, white);
    HOLO_REQUIRE_GPU_RAYS(scene, occlusion);
    const Camera camera = LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 20.0, 16.0 / 9.0, 0.0711);
    ScenePoints points;
    points.resize(64);
    for (std::size_t p = 0; p < points.size(); ++p) {
        points.position[0][p] = 0.0f, points.position[1][p] = 0.0f, points.position[2][p] = -5.0f;
        points.normal[2][p] = 1.0f;
    }
    std::vector<uint16_t> masks;
    for (uint64_t f = 0; f < 4; ++f) {
        OcclusionSettings settings;
        settings.frame = f;
        occlusion->SegmentMasks(camera, points, nullptr, settings, masks, nullptr);
        for (uint16_t mask : masks) EXPECT_EQ(mask, 0x0FF0) << "frame " << f;
    }
    // Move the half-plane to x >= -1: every ray then crosses it (at x = 0.8 lx > -1), so all
    // 16 segments are hidden.
    Scene moved = scene;
    for (std::size_t v = 4; v < moved.VertexCount(); ++v) moved.positions[3 * v] -= 1.0f;
    occlusion->UpdateScene(moved);
    const RayTracer tracer(moved);
    std::vector<uint16_t> reference;
    OcclusionSettings settings;
    ComputeSegmentMasks(tracer, camera, points, nullptr, settings, reference);
    occlusion->SegmentMasks(camera, points, nullptr, settings, masks, nullptr);
    EXPECT_EQ(masks, reference);
    for (uint16_t mask : masks) EXPECT_EQ(mask, 0u);
}

// The point source of the frame renderer: render.rays = "auto" with render.backend =
// "vulkan" makes the primary rays, shades and casts the occlusion rays on the GPU and says so
// in the frame's stats (timings.json's rays_device); "cpu" keeps them on Embree. The same
// points and masks. A point's amplitude carries its visibility weight (the share of its 16
// segments left visible) and its shadow rays' verdicts, so one segment or shadow ray that the
// two devices decide differently (the >= 99.9% of segments allowed below: up to 8 of these
// 8000) changes one amplitude: the amplitudes must agree for >= 99% of the 500 points
// (measured on lavapipe: 500 of 500 in about 100 runs, 498 once on a loaded machine).
TEST(VulkanRays, PointSourceChoosesTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    const RunOptions o = SmallRunOptions({"render.points=500", "render.backend=\"vulkan\""});
    auto pipeline = std::make_shared<PointPipeline>(o);
    HOLO_REQUIRE_GPU_RAYS(pipeline->GetScene(), occlusion);
    Stats gpuStats;
    // The sources own the buffers their inputs point into: kept while the inputs are read.
    const PointSource gpuSource = ScenePointSource(pipeline);
    // The rays left running where the caller takes the rest later, as on a GPU (lavapipe waits).
    const testing::ScopedEnvironment later("HOLO_VULKAN_RAYS_WAIT", "0");
    SplatInput gpu = gpuSource(0, gpuStats);
    // The points and masks stay on the device until asked for (SplatInput::download).
    ASSERT_TRUE(gpu.download);
    EXPECT_TRUE(gpu.points->empty());
    EXPECT_EQ(gpu.segmentMasks, nullptr);
    EXPECT_TRUE(gpu.deviceMasks);
    // The rays' submission is left running (SplatInput::finish, which the frame renderer calls
    // once the splat is recorded): their figures come with it, the points' count too (until
    // then deviceOnly is its bound, the samples).
    ASSERT_TRUE(gpu.finish);
    EXPECT_EQ(gpuStats.labels.count("rays_device"), 0u);
    const std::size_t onDevice = gpu.finish(gpuStats);
    EXPECT_LE(onDevice, gpu.deviceOnly);
    EXPECT_EQ(gpuStats.counters["rays_unwaited"], 1);
    EXPECT_EQ(gpuStats.counters.count("hologram_points_read_back"), 0u);
    gpu = gpu.download(gpuStats, false);
    EXPECT_FALSE(gpu.download);
    EXPECT_EQ(gpu.points->size(), onDevice);
    EXPECT_EQ(gpuStats.counters["hologram_points_read_back"], int64_t(onDevice));
    EXPECT_EQ(gpuStats.labels["rays_device"], occlusion->DeviceName());
    EXPECT_EQ(gpuStats.milliseconds.count("gpu_scatter"), 1u);
    EXPECT_EQ(gpuStats.milliseconds.count("gpu_occlusion"), 1u);
    EXPECT_EQ(gpuStats.milliseconds.count("gpu_shade"), 1u);
    EXPECT_EQ(gpuStats.milliseconds.count("gpu_project"), 1u);
    EXPECT_EQ(gpuStats.labels["device_project"], occlusion->DeviceName());
    RunOptions cpuOptions = o;
    cpuOptions.render.rays = RayDevice::Cpu;
    Stats cpuStats;
    const PointSource cpuSource = ScenePointSource(std::make_shared<PointPipeline>(cpuOptions));
    const SplatInput cpu = cpuSource(0, cpuStats);
    EXPECT_EQ(cpuStats.labels["rays_device"], "cpu");
    ASSERT_EQ(gpu.points->size(), cpu.points->size());
    std::size_t sameAmplitude = 0;
    for (std::size_t i = 0; i < gpu.points->size(); ++i)
        sameAmplitude += std::abs(gpu.points->amplitude[i] - cpu.points->amplitude[i]) <=
                         1e-5f * std::max(std::abs(cpu.points->amplitude[i]), 1e-6f);
    EXPECT_GE(double(sameAmplitude), 0.99 * double(gpu.points->size()));
    EXPECT_EQ(gpu.points->channel, cpu.points->channel);
    std::vector<uint16_t> a(gpu.segmentMasks, gpu.segmentMasks + gpu.points->size()),
        b(cpu.segmentMasks, cpu.segmentMasks + cpu.points->size());
    EXPECT_GE(SegmentAgreement(a, b), 0.999);
    // The culled segments the device counted (occlusion_mask.glsl StoreMask) are its masks'.
    EXPECT_EQ(gpuStats.counters["segments_culled"], int64_t(CountOcclusion(a).segmentsCulled));
    EXPECT_GT(gpuStats.counters["segments_culled"], 0);
}

// The occlusion rays of the points the projection left on the device
// (DeviceRays::FrameSegmentMasks: project.comp writes their positions, culling normals and
// channels) against the same rays of the points packed and uploaded by the host
// (SegmentMasks, the hand-off before) and against Embree, on the demo's 4000 raycast points
// made, shaded and projected on the device, two frames: the same masks to the bit as the
// host's (the same floats reach the same shader), no point uploaded on the device path and
// every point on the host's; >= 99.9% of segments as Embree's. A host SegmentMasks in
// between, and HOLO_VULKAN_HOST_POINTS=1, send FrameSegmentMasks back to the upload.
// Measured on lavapipe: identical masks, 0 points uploaded; 100% agreement with Embree.
TEST(VulkanRays, OcclusionReadsTheProjectedPointsOnTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    const RunOptions o = SmallRunOptions({"render.points=4000", "render.rays=\"gpu\""});
    const PointPipeline pipeline(o);
    DeviceRays* rays = pipeline.GpuRays();
    if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    FramePoints frame;
    for (int f = 0; f < 2; ++f) {
        pipeline.Frame(f, frame);
        ASSERT_GT(frame.size(), 1000u);
        EXPECT_NE(frame.deviceCopy, 0u);
        const OcclusionSettings settings = OcclusionSettingsFor(o, pipeline, uint64_t(f));
        std::vector<uint16_t> onDevice, uploaded, again, embree;
        Stats deviceStats, hostStats, againStats;
        rays->FrameSegmentMasks(frame, settings, onDevice, &deviceStats);
        rays->SegmentMasks(frame.camera, frame.scene, frame.hologram.channel.data(), settings, uploaded,
                           &hostStats);
        rays->FrameSegmentMasks(frame, settings, again, &againStats);  // its device copy is overwritten now
        ComputeSegmentMasks(pipeline.Tracer(), frame.camera, frame.scene, frame.hologram.channel.data(),
                            settings, embree);
        const double agreement = SegmentAgreement(onDevice, embree);
        const int64_t culled = int64_t(CountOcclusion(onDevice).segmentsCulled);
        fmt::print(
            "frame {}: {} points, masks equal to the host's upload: {}, {} segments culled, {:.6f} of "
            "segments as Embree's\n",
            f, frame.size(), onDevice == uploaded, culled, agreement);
        EXPECT_EQ(onDevice, uploaded);
        EXPECT_EQ(again, uploaded);
        EXPECT_EQ(deviceStats.counters.count("occlusion_points_uploaded"), 0u);
        EXPECT_EQ(hostStats.counters["occlusion_points_uploaded"], int64_t(frame.size()));
        EXPECT_EQ(againStats.counters["occlusion_points_uploaded"], int64_t(frame.size()));
        EXPECT_GE(agreement, 0.999);
        EXPECT_GT(culled, 0);
    }
    setenv("HOLO_VULKAN_HOST_POINTS", "1", 1);
    pipeline.Frame(0, frame);
    std::vector<uint16_t> forced;
    Stats forcedStats;
    rays->FrameSegmentMasks(frame, OcclusionSettingsFor(o, pipeline, 0), forced, &forcedStats);
    unsetenv("HOLO_VULKAN_HOST_POINTS");
    EXPECT_EQ(forcedStats.counters["occlusion_points_uploaded"], int64_t(frame.size()));
}

// The occlusion rays joined to the projection's submission (PointPipeline::Frame with a
// JoinedOcclusion, DeviceRays::ShadeAndProject) against their own (FrameSegmentMasks after
// the frame): the same masks, rays and culled segments, the same hologram points, one
// submission for the whole frame's rays instead of two; with the hologram points kept on the
// device (HostPoints::None) the masks stay there too, and DownloadFrame brings the same ones.
// Measured on lavapipe: identical masks and points.
TEST(VulkanRays, OcclusionRaysJoinTheProjection) {
    HOLO_SKIP_UNDER_ASAN();
    const RunOptions o = SmallRunOptions({"render.points=4000", "render.rays=\"gpu\""});
    const PointPipeline pipeline(o);
    DeviceRays* rays = pipeline.GpuRays();
    if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    for (int f = 0; f < 2; ++f) {
        const OcclusionSettings settings = OcclusionSettingsFor(o, pipeline, uint64_t(f));
        FramePoints separate, together, kept;
        std::vector<uint16_t> separateMasks, togetherMasks, keptMasks;
        uint64_t before = rays->Submissions();
        pipeline.Frame(f, separate, nullptr, HostPoints::Hologram);
        const OcclusionStats own = rays->FrameSegmentMasks(separate, settings, separateMasks, nullptr);
        EXPECT_EQ(rays->Submissions() - before, 2u);
        JoinedOcclusion joined;
        joined.settings = settings;
        joined.masks = &togetherMasks;
        PointStats stats;
        before = rays->Submissions();
        pipeline.Frame(f, together, &stats, HostPoints::Hologram, &joined);
        EXPECT_EQ(rays->Submissions() - before, 1u) << "the primary rays, shading, projection and occlusion rays";
        ASSERT_TRUE(joined.cast);
        ASSERT_GT(separate.size(), 1000u);
        ASSERT_EQ(together.size(), separate.size());
        EXPECT_EQ(togetherMasks, separateMasks);
        EXPECT_EQ(joined.stats.rays, own.rays);
        EXPECT_EQ(joined.stats.segmentsCulled, own.segmentsCulled);
        EXPECT_GT(own.segmentsCulled, 0u);
        EXPECT_EQ(joined.stats.segmentsCulled, CountOcclusion(togetherMasks).segmentsCulled);
        for (std::size_t i = 0; i < separate.size(); ++i) {
            ASSERT_EQ(together.hologram.x[i], separate.hologram.x[i]) << i;
            ASSERT_EQ(together.hologram.amplitude[i], separate.hologram.amplitude[i]) << i;
            ASSERT_EQ(together.diskRadius[i], separate.diskRadius[i]) << i;
        }
        fmt::print("frame {}: {} points, {} segments culled, joined masks equal: {}, device time of the "
                   "occlusion rays {:.2f} ms\n",
                   f, together.size(), joined.stats.segmentsCulled, togetherMasks == separateMasks,
                   stats.gpuOcclusionMs);
        // Kept on the device: the masks too, until downloaded.
        JoinedOcclusion onDevice;
        onDevice.settings = settings;
        onDevice.masks = &keptMasks;
        pipeline.Frame(f, kept, nullptr, HostPoints::None, &onDevice);
        ASSERT_EQ(kept.deviceOnly, separate.size());
        EXPECT_TRUE(keptMasks.empty());
        EXPECT_EQ(onDevice.stats.segmentsCulled, own.segmentsCulled);
        rays->DownloadFrame(kept, &keptMasks, nullptr);
        EXPECT_EQ(keptMasks, separateMasks);
        ASSERT_EQ(kept.size(), separate.size());
        for (std::size_t i = 0; i < separate.size(); ++i) ASSERT_EQ(kept.hologram.depth[i], separate.hologram.depth[i]) << i;
    }
}

// `holo render --backend vulkan --set render.rays=gpu`, the shading reading the surface
// points the device made and the occlusion rays the projected points on the device, against
// the same run with the host hand-offs (HOLO_VULKAN_HOST_SURFACES=1, HOLO_VULKAN_HOST_POINTS=1):
// the same phase maps to the byte (the same floats reach the same shaders), no shading or
// occlusion point uploaded and no scene point read back (timings.json's counters; the
// renderer's source asks for no host copy of the scene points), every one with the switches, and stage_devices naming the GPU for every stage. `prepare`: the splat's
// preparation (HOLO_VULKAN_PREPARE; "" the default, the host's on lavapipe); with "gpu" it
// reads the projection's points and the occlusion rays' masks on the device too, so that no
// point is uploaded for the splat either (splat_points_uploaded), and all 600 are with the
// switch. Lavapipe: 2.5-4 s a run (4 s with Mesa's shader cache off).
void RenderWithDevicePoints(const std::string& prepare) {
    const testing::ScopedTempDir dir;
    const std::string args =
        "render --backend vulkan --set render.rays=gpu --set slm.width=64 --set slm.height=36 --points 300 "
        "--frames 2";
    const std::string env = prepare.empty() ? std::string() : "HOLO_VULKAN_PREPARE=" + prepare + " ";
    const std::filesystem::path device = dir.Path() / "device", host = dir.Path() / "host";
    const testing::CommandRun a =
        testing::RunCommand(fmt::format("{}{} {} --out {}", env, HOLO_BINARY, args, device.string()));
    const testing::CommandRun b = testing::RunCommand(
        fmt::format("{}HOLO_VULKAN_HOST_POINTS=1 HOLO_VULKAN_HOST_SURFACES=1 {} {} --out {}", env, HOLO_BINARY,
                    args, host.string()));
    ASSERT_EQ(a.status, 0) << a.out;
    ASSERT_EQ(b.status, 0) << b.out;
    const std::string timings = testing::ReadText((device / "timings.json").string());
    if (timings.find("\"rays_device\": \"cpu\"") != std::string::npos)
        GTEST_SKIP() << "the Vulkan device has no ray tracing: " << a.out;
    EXPECT_EQ(timings.find("occlusion_points_uploaded"), std::string::npos) << timings;
    EXPECT_EQ(timings.find("splat_points_uploaded"), std::string::npos) << timings;
    EXPECT_EQ(timings.find("shade_points_uploaded"), std::string::npos) << timings;
    EXPECT_EQ(timings.find("surface_points_read_back"), std::string::npos) << timings;
    for (const char* stage : {"scatter", "shade", "project", "occlusion", "splat", "propagate", "encode"}) {
        EXPECT_NE(timings.find(fmt::format("\"{}\": \"", stage)), std::string::npos) << stage << "\n"
                                                                                     << timings;
        EXPECT_EQ(timings.find(fmt::format("\"{}\": \"cpu\"", stage)), std::string::npos) << stage << "\n"
                                                                                          << timings;
    }
    const std::string hostTimings = testing::ReadText((host / "timings.json").string());
    EXPECT_NE(hostTimings.find("occlusion_points_uploaded"), std::string::npos);
    EXPECT_NE(hostTimings.find("\"shade_points_uploaded\": 600"), std::string::npos) << hostTimings;
    EXPECT_NE(hostTimings.find("\"surface_points_read_back\": 600"), std::string::npos) << hostTimings;
    // The same rays cast, counted on the device or on the host.
    for (const char* counter : {"\"rays\"", "\"shadow_rays\"", "\"occlusion_rays\""}) {
        const auto value = [&](const std::string& text) {
            const std::size_t at = text.find(counter);
            return at == std::string::npos ? std::string() : text.substr(at, text.find_first_of(",}", at) - at);
        };
        EXPECT_FALSE(value(timings).empty()) << counter;
        EXPECT_EQ(value(timings), value(hostTimings)) << counter;
    }
    // The hologram points come back where the host prepares the splat, every frame's; with the
    // switches every frame's come back with the projection; where the device prepares, none
    // (hologram.wrp = "auto" on the Vulkan backend chooses the paper's plane without them:
    // FirstFrameComesBackWhereThePlanesNeedItsPoints has a layout that needs them).
    const auto counter = [](const std::string& text, const char* name) {
        const std::size_t at = text.find(fmt::format("\"{}\": ", name));
        return at == std::string::npos ? int64_t(-1) : std::stoll(text.substr(text.find(':', at) + 1));
    };
    const int64_t points = counter(timings, "points");
    EXPECT_GT(points, 0);
    EXPECT_EQ(counter(hostTimings, "points"), points);
    EXPECT_EQ(counter(hostTimings, "hologram_points_read_back"), points) << hostTimings;
    if (prepare == "gpu") {
        EXPECT_NE(timings.find("\"splat_prepare\": \""), std::string::npos) << timings;
        EXPECT_EQ(timings.find("\"splat_prepare\": \"cpu\""), std::string::npos) << timings;
        EXPECT_NE(hostTimings.find("\"splat_points_uploaded\": 600"), std::string::npos) << hostTimings;
        EXPECT_EQ(counter(timings, "hologram_points_read_back"), -1) << "nothing read back\n" << timings;
    } else {
        EXPECT_EQ(counter(timings, "hologram_points_read_back"), points) << timings;
    }
    // The colour balance: the device's sums are the host's bits.
    EXPECT_EQ(testing::ReadText((device / "channel_power.json").string()),
              testing::ReadText((host / "channel_power.json").string()));
    for (const char* channel : {"r", "g", "b"})
        for (const char* f : {"000", "001"}) {
            const std::string name = fmt::format("phase_{}_{}.png", channel, f);
            EXPECT_EQ(testing::ReadText((device / name).string()), testing::ReadText((host / name).string()))
                << name;
        }
}

TEST(VulkanRays, RenderWithDevicePointsEqualsTheHostHandOff) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanProblem().empty()) GTEST_SKIP() << "no Vulkan backend: " << VulkanProblem();
    RenderWithDevicePoints("");
}

// A frame without light (scene.ambient 0, the one light at intensity 0) warns once, on the
// CPU's rays as on the GPU's. There the projection flags that no point has light
// (project.comp's HOLO_PROJECT_LIT) and the points come back for the host's warning: every
// frame's points are read back, where a lit run reads back only the first frame's
// (RenderWithDevicePoints); with the rays left running beside the splat's recording too.
TEST(VulkanRays, BlackFrameWarnsWithThePointsOnTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanDevicePrepareProblem().empty())
        GTEST_SKIP() << "no preparation on the device: " << VulkanDevicePrepareProblem();
    const testing::ScopedTempDir dir;
    const std::string args =
        "render --set slm.width=64 --set slm.height=36 --points 300 --frames 2 --set 'scene.ambient=[0,0,0]' "
        "--set 'scene.lights=[{type=\"directional\", direction=[0,0,-1], intensity=0.0}]'";
    // gpu-later: the rays left running while the splat is recorded (HOLO_VULKAN_RAYS_WAIT=0, as
    // on a GPU): their points come back after it, for the same warning.
    for (const std::string rays : {"cpu", "gpu", "gpu-later"}) {
        const std::filesystem::path out = dir.Path() / rays;
        const testing::CommandRun run = testing::RunCommand(fmt::format(
            "HOLO_VULKAN_PREPARE=gpu HOLO_VULKAN_RAYS_WAIT={} {} {} --backend vulkan --set render.rays={} --out {}",
            rays == "gpu-later" ? 0 : 1, HOLO_BINARY, args, rays.substr(0, 3), out.string()));
        ASSERT_EQ(run.status, 0) << run.out;
        const std::string warning = "every point of frame 0 is black";
        ASSERT_NE(run.out.find(warning), std::string::npos) << run.out;
        EXPECT_EQ(run.out.find(warning, run.out.find(warning) + 1), std::string::npos) << "warned once\n" << run.out;
        if (rays == "cpu") continue;
        const std::string timings = testing::ReadText((out / "timings.json").string());
        if (timings.find("\"rays_device\": \"cpu\"") != std::string::npos)
            GTEST_SKIP() << "the Vulkan device has no ray tracing: " << run.out;
        EXPECT_NE(timings.find("\"points\": 600"), std::string::npos) << timings;
        EXPECT_NE(timings.find("\"hologram_points_read_back\": 600"), std::string::npos) << timings;
        EXPECT_EQ(timings.find("\"rays_unwaited\": 2") != std::string::npos, rays == "gpu-later") << timings;
    }
}

// The rays left running while the splat is recorded (DeviceRays::ShadeAndProject's `later`,
// SplatInput::finish): `holo render` with the preparation on the device against the same run
// with HOLO_VULKAN_RAYS_WAIT=1 (the host waits for the rays before it records the splat): the
// same phase maps and colour balance to the byte, the same points, rays, culled segments and
// fragments; every frame's rays unwaited, none with the switch. On a triangle that most
// samples miss (149 points of 1200 samples over three frames: the splat launched over the
// samples, the hits' count read on the device), compute and mesh splat; and viewports:2, lit
// and without light (its draw's count read on the device: 0 points, the first frame, whose
// draw is submitted alone, waited for).
TEST(VulkanRays, SplatRecordedWhileTheRaysRun) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanDevicePrepareProblem().empty())
        GTEST_SKIP() << "no preparation on the device: " << VulkanDevicePrepareProblem();
    const testing::ScopedTempDir dir;
    testing::WriteText(dir.File("triangle.obj"), "v -1 -1 0\nv 1 -1 0\nv -1 1 0\nf 1 2 3\n");
    struct Case {
        std::string name, args;
        int64_t unwaited;
        int64_t samples;  // over the three frames
        bool missing;     // samples without a point
    };
    const std::string triangle = "--points 400 --scene " + dir.File("triangle.obj");
    const std::string viewports = "--points 1500 --set 'render.scatter=\"viewports:2\"'";
    std::vector<Case> cases = {{"compute", triangle, 3, 1200, true}};
    if (VulkanMeshProblem().empty())
        cases.push_back({"mesh", triangle + " --set 'render.splat=\"mesh\"'", 3, 1200, true});
    cases.push_back({"viewports", viewports, 3, 4500, false});
    cases.push_back({"viewports-dark",
                     viewports + " --set 'scene.ambient=[0,0,0]' --set 'scene.lights=[{type=\"directional\", "
                                 "direction=[0,0,-1], intensity=0.0}]'",
                     2, 4500, true});
    const auto counter = [](const std::string& text, const char* name) {
        const std::size_t at = text.find(fmt::format("\"{}\": ", name));
        return at == std::string::npos ? int64_t(-1) : std::stoll(text.substr(text.find(':', at) + 1));
    };
    for (const Case& c : cases) {
        std::array<std::filesystem::path, 2> out;
        for (int wait = 0; wait < 2; ++wait) {
            out[wait] = dir.Path() / fmt::format("{}_{}", c.name, wait);
            const testing::CommandRun run = testing::RunCommand(fmt::format(
                "HOLO_VULKAN_PREPARE=gpu HOLO_VULKAN_RAYS_WAIT={} {} render --backend vulkan --set render.rays=gpu "
                "--set slm.width=64 --set slm.height=36 --frames 3 {} --out {}",
                wait, HOLO_BINARY, c.args, out[wait].string()));
            ASSERT_EQ(run.status, 0) << run.out;
        }
        const std::string later = testing::ReadText((out[0] / "timings.json").string());
        const std::string waited = testing::ReadText((out[1] / "timings.json").string());
        if (later.find("\"rays_device\": \"cpu\"") != std::string::npos)
            GTEST_SKIP() << "the Vulkan device has no ray tracing";
        EXPECT_EQ(counter(later, "rays_unwaited"), c.unwaited) << c.name << "\n" << later;
        EXPECT_EQ(counter(waited, "rays_unwaited"), -1) << c.name << "\n" << waited;
        const int64_t points = counter(later, "points");
        EXPECT_GE(points, 0) << c.name;
        EXPECT_EQ(points < c.samples, c.missing) << c.name << ": " << points << " points";
        for (const char* name : {"points", "rays", "shadow_rays", "occlusion_rays", "segments_culled", "fragments"})
            EXPECT_EQ(counter(later, name), counter(waited, name)) << c.name << " " << name;
        for (const char* file : {"phase_r_000.png", "phase_g_001.png", "phase_b_002.png", "channel_power.json"})
            EXPECT_EQ(testing::ReadText((out[0] / file).string()), testing::ReadText((out[1] / file).string()))
                << c.name << " " << file;
    }
}

// hologram.wrp = 2 (two planes at the fewest-fragment depths of the first frame's points,
// PlanesNeedPoints): the first frame's hologram points come back to choose them, the second's
// stay on the device; the same phase maps as with every frame's points read back
// (HOLO_VULKAN_HOST_POINTS=1).
TEST(VulkanRays, FirstFrameComesBackWhereThePlanesNeedItsPoints) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanDevicePrepareProblem().empty())
        GTEST_SKIP() << "no preparation on the device: " << VulkanDevicePrepareProblem();
    const testing::ScopedTempDir dir;
    const std::string args = "render --backend vulkan --set render.rays=gpu --set hologram.wrp=2 --set slm.width=64 "
                             "--set slm.height=36 --points 300 --frames 2";
    for (const char* env : {"", "HOLO_VULKAN_HOST_POINTS=1 "}) {
        const testing::CommandRun run = testing::RunCommand(fmt::format(
            "{}HOLO_VULKAN_PREPARE=gpu {} {} --out {}", env, HOLO_BINARY, args, (dir.Path() / (*env ? "host" : "device")).string()));
        ASSERT_EQ(run.status, 0) << run.out;
    }
    const std::string timings = testing::ReadText((dir.Path() / "device" / "timings.json").string());
    if (timings.find("\"rays_device\": \"cpu\"") != std::string::npos)
        GTEST_SKIP() << "the Vulkan device has no ray tracing";
    const auto counter = [](const std::string& text, const char* name) {
        const std::size_t at = text.find(fmt::format("\"{}\": ", name));
        return at == std::string::npos ? int64_t(-1) : std::stoll(text.substr(text.find(':', at) + 1));
    };
    const int64_t points = counter(timings, "points"), first = counter(timings, "hologram_points_read_back");
    EXPECT_GT(first, 0) << timings;
    EXPECT_LT(first, points) << "the second frame's points stay on the device\n" << timings;
    EXPECT_NE(timings.find("2 planes"), std::string::npos) << timings;
    for (const char* channel : {"r", "g", "b"})
        for (const char* f : {"000", "001"}) {
            const std::string name = fmt::format("phase_{}_{}.png", channel, f);
            EXPECT_EQ(testing::ReadText((dir.Path() / "device" / name).string()),
                      testing::ReadText((dir.Path() / "host" / name).string()))
                << name;
        }
}

TEST(VulkanRays, SplatPreparationReadsTheDevicesPoints) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanDevicePrepareProblem().empty())
        GTEST_SKIP() << "no preparation on the device: " << VulkanDevicePrepareProblem();
    RenderWithDevicePoints("gpu");
}

// Where the device has no ray tracing (forced here by HOLO_VULKAN_NO_RAY_TRACING), render.rays
// = "gpu" falls back to Embree with a message naming the key, and the run succeeds.
TEST(VulkanRays, NoRayTracingFallsBackToTheCpuWithAMessage) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanProblem().empty()) GTEST_SKIP() << "no Vulkan backend: " << VulkanProblem();
    const std::filesystem::path out = testing::TestTempRoot() / "vulkan_rays_fallback";
    const testing::CommandRun run = testing::RunCommand(fmt::format(
        "HOLO_VULKAN_NO_RAY_TRACING=1 {} render --set slm.width=64 --set slm.height=36 --points 300 "
        "--set render.rays=gpu --out {}",
        HOLO_BINARY, out.string()));
    ASSERT_EQ(run.status, 0) << run.out;
    EXPECT_NE(run.out.find("render.rays = \"gpu\""), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("HOLO_VULKAN_NO_RAY_TRACING"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("on the CPU"), std::string::npos) << run.out;
    EXPECT_NE(testing::ReadText((out / "timings.json").string()).find("\"rays_device\": \"cpu\""),
              std::string::npos);
}

// `holo render --set render.rays=gpu` on the CPU backend: the primary rays, the shading, the
// projection and the occlusion rays on the device, the splat on the host, which timings.json
// says. The CPU backend reads no device's points (FrameBackend::ReadsDevicePoints): the first
// frame's are downloaded, and from then on they come with their projection, one submission a
// frame for the rays (ray_submissions: 2 + 1 + 1 over three frames; the points of all three
// read back). (With --backend vulkan the first frame pays lavapipe's FFT compilation, some
// 15 s: PointSourceChoosesTheDevice covers "auto" there.)
TEST(VulkanRays, RenderWithGpuRaysOnTheCpuBackend) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanProblem().empty()) GTEST_SKIP() << "no Vulkan backend: " << VulkanProblem();
    const std::filesystem::path out = testing::TestTempRoot() / "vulkan_rays_render";
    std::filesystem::remove_all(out);
    const testing::CommandRun run = testing::RunHolo(fmt::format(
        "render --backend cpu --set render.rays=gpu --set slm.width=64 --set slm.height=36 --points 500 --frames 3 "
        "--out {}",
        out.string()));
    ASSERT_EQ(run.status, 0) << run.out;
    const std::string timings = testing::ReadText((out / "timings.json").string());
    if (timings.find("\"rays_device\": \"cpu\"") != std::string::npos)
        GTEST_SKIP() << "the Vulkan device has no ray tracing: " << run.out;
    for (const char* key :
         {"\"rays_device\"", "\"gpu_scatter\"", "\"gpu_shade\"", "\"gpu_project\"", "\"gpu_occlusion\"",
          "\"backend\": \"cpu\"", "\"stage_devices\"", "\"splat\": \"cpu\"", "\"encode\": \"cpu\""})
        EXPECT_NE(timings.find(key), std::string::npos) << key << "\n" << timings;
    // The rays' stages name the device, not the CPU.
    for (const char* key :
         {"\"scatter\": \"cpu\"", "\"shade\": \"cpu\"", "\"project\": \"cpu\"", "\"occlusion\": \"cpu\""})
        EXPECT_EQ(timings.find(key), std::string::npos) << key << "\n" << timings;
    EXPECT_NE(timings.find("\"ray_submissions\": 4,"), std::string::npos) << timings;
    EXPECT_NE(timings.find("\"hologram_points_read_back\": 1500,"), std::string::npos) << timings;
}

// `holo points --backend vulkan` (render.rays = "auto" on Vulkan) writes the GPU's points:
// --stats names the device and its gpu_scatter time, and the file has as many points as the
// CPU's (render.rays = "cpu").
TEST(VulkanRays, PointsCommandWritesTheGpusPoints) {
    HOLO_SKIP_UNDER_ASAN();
    if (!VulkanProblem().empty()) GTEST_SKIP() << "no Vulkan backend: " << VulkanProblem();
    const testing::ScopedTempDir dir;
    const std::string small = "--set slm.width=64 --set slm.height=36 --points 500 --stats";
    const testing::CommandRun gpu =
        testing::RunHolo(fmt::format("points --backend vulkan {} --out {}", small, dir.File("gpu.ply")));
    ASSERT_EQ(gpu.status, 0) << gpu.out;
    if (gpu.out.find("rays on cpu") != std::string::npos) GTEST_SKIP() << "no GPU rays: " << gpu.out;
    EXPECT_NE(gpu.out.find("gpu_scatter"), std::string::npos) << gpu.out;
    const testing::CommandRun cpu = testing::RunHolo(
        fmt::format("points --backend vulkan --set render.rays=cpu {} --out {}", small, dir.File("cpu.ply")));
    ASSERT_EQ(cpu.status, 0) << cpu.out;
    EXPECT_NE(cpu.out.find("rays on cpu"), std::string::npos) << cpu.out;
    auto header = [](const std::string& text) { return text.substr(0, text.find("end_header")); };
    EXPECT_EQ(header(testing::ReadText(dir.File("gpu.ply"))), header(testing::ReadText(dir.File("cpu.ply"))));
    EXPECT_NE(header(testing::ReadText(dir.File("gpu.ply"))).find("element vertex"), std::string::npos);
}

TEST(VulkanRays, UnknownRaysValueIsAnInputError) {
    const testing::CommandRun run = testing::RunHolo("render --set render.rays=metal --out /nonexistent/x");
    EXPECT_EQ(run.status, 2) << run.out;
    EXPECT_NE(run.out.find("render.rays"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace holo
