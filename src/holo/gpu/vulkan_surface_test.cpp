// The raycast scatterer's surface points made on the device (DeviceRays::PrimaryPoints,
// shaders/surface.comp, scene/surface_math.h) against the host's StoreHit on the same hits
// (HOLO_VULKAN_HOST_SURFACES=1) and against the CPU's Embree, on a scene that reads every
// attribute: a textured quad whose texture coordinates repeat, a vertex-coloured quad behind
// it under a rotation, smooth normals that are not the faces', two materials. Small sizes for
// lavapipe in CI; skipped where no device traces rays.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "holo/gpu/device_rays.h"
#include "holo/gpu/gpu_test_support.h"
#include "holo/io/test_support.h"
#include "holo/project/pipeline.h"
#include "holo/scatter/scatter.h"
#include "holo/scene/ray_tracer.h"
#include "holo/shade/shade.h"
#include "holo/splat/occlusion.h"
#include "holo/util/config.h"

namespace holo {
namespace {

using testing::SmallRunOptions;

Scene AttributeScene() {
    Scene scene;
    scene.source = "surface attribute test scene";
    testing::Lcg random(7);
    Texture texture;
    texture.name = "noise";
    texture.width = 5, texture.height = 3;
    for (int i = 0; i < 5 * 3 * 3; ++i) texture.srgb.push_back(uint8_t(random.Next() >> 56));
    scene.textures.push_back(texture);
    const uint32_t textured = scene.AddMaterial({"textured", {0.9f, 0.7f, 0.5f}, 0});
    const uint32_t plain = scene.AddMaterial({"plain", {0.3f, 0.6f, 0.9f}, -1});
    const std::vector<float> quad = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
    const std::vector<uint32_t> indices = {0, 1, 2, 0, 2, 3};
    // Normals leaning different ways at each corner (AddMesh normalises them).
    const std::vector<float> normals = {0.3f, 0, 1, 0, -0.4f, 1, -0.2f, 0.2f, 1, 0.1f, 0.5f, 1};
    const std::vector<float> uvs = {-0.7f, -0.3f, 2.4f, -0.3f, 2.4f, 1.9f, -0.7f, 1.9f};
    scene.AddMesh(quad, indices, textured, Scene::kIdentity, normals, uvs);
    // Behind it, turned 30 degrees about y and shifted right: vertex colours, no uvs (filled 0).
    const double c = std::cos(0.5236), s = std::sin(0.5236);
    const std::array<double, 16> turned{c, 0, s, 1.2, 0, 1, 0, 0.3, -s, 0, c, -0.6, 0, 0, 0, 1};
    const std::vector<float> colors = {1, 0.2f, 0.2f, 0.2f, 1, 0.2f, 0.2f, 0.2f, 1, 1, 1, 0.5f};
    scene.AddMesh(quad, indices, plain, turned, {}, {}, colors);
    return scene;
}

// worst = max(worst, d), where a difference that is not a number is the worst.
void Grow(double& worst, double d) { worst = std::isnan(d) ? INFINITY : std::max(worst, d); }

// The largest difference of one attribute between two sets of points, over its k arrays
// (infinity where either is not a number).
template <std::size_t K>
double LargestDifference(const std::array<PointArray<float>, K>& a, const std::array<PointArray<float>, K>& b) {
    double worst = 0.0;
    for (std::size_t k = 0; k < K; ++k)
        for (std::size_t i = 0; i < a[k].size(); ++i) Grow(worst, std::abs(double(a[k][i]) - double(b[k][i])));
    return worst;
}
double LargestDifference(const PointArray<float>& a, const PointArray<float>& b) {
    return LargestDifference(std::array<PointArray<float>, 1>{a}, std::array<PointArray<float>, 1>{b});
}

// (1) The device's points against the host's from the same device hits: the same count, the
// image position, lens point and weight copied exactly, and position, both normals, albedo
// and view depth within 1e-6 (of the scene's diagonal for positions): the same arithmetic,
// which a GPU that fuses multiply-adds may change in the last bits. Measured on lavapipe
// (llvmpipe, LLVM 15.0.6): equal, bit for bit, in every attribute. (2) The textured quad's
// albedos vary (the texture is read), and the second quad's carry its vertex colours. For the
// raycast scatterer, the gbuffer (its samples pick their pixels on the device) and viewports:2
// (its dense views made on the device, a miss a zero point; the points drawn from them by
// their luminance on the host, so from the same radiances the same points).
void ExpectDevicePointsEqualTheHosts(const std::string& scatter) {
    const PointPipeline gpu(AttributeScene(),
                            SmallRunOptions({"render.points=4000", "render.rays=\"gpu\"",
                                             fmt::format("render.scatter=\"{}\"", scatter)}),
                            LoadOptions{false});
    if (!gpu.GpuRays()) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    for (int frame = 0; frame < 2; ++frame) {
        PointStats deviceStats, hostStats;
        const FramePoints device = gpu.Frame(frame, &deviceStats);
        FramePoints host;
        {
            testing::ScopedEnvironment hostSurfaces("HOLO_VULKAN_HOST_SURFACES", "1");
            host = gpu.Frame(frame, &hostStats);
        }
        // Nothing of the device's points went up to be shaded, all of the host's did (viewports:
        // its drawn points go up shaded either way, its views only on the host's path).
        const uint64_t drawn = scatter.rfind("viewports", 0) == 0 ? device.scene.size() : 0;
        EXPECT_EQ(deviceStats.shadePointsUploaded, drawn);
        EXPECT_GT(hostStats.shadePointsUploaded, drawn);
        const ScenePoints &a = device.scene, &b = host.scene;
        ASSERT_EQ(a.size(), b.size());
        ASSERT_GT(a.size(), 500u);  // 888 of 4000 samples hit on frame 0
        // viewports:K's points are drawn from its views on the host (the views the device made).
        if (scatter.rfind("viewports", 0) != 0) {
            EXPECT_NE(a.deviceCopy, 0u) << "the device made these points";
        }
        EXPECT_EQ(b.deviceCopy, 0u) << "the host made these points";
        const double diagonal = gpu.GetScene().ComputeBounds().Diagonal();
        const double position = LargestDifference(a.position, b.position) / diagonal;
        const double normal = LargestDifference(a.normal, b.normal);
        const double geometric = LargestDifference(a.geometricNormal, b.geometricNormal);
        const double albedo = LargestDifference(a.albedo, b.albedo);
        double depth = 0.0;
        for (std::size_t i = 0; i < a.size(); ++i)
            Grow(depth, std::abs(double(a.viewDepth[i]) - double(b.viewDepth[i])) / std::abs(double(b.viewDepth[i])));
        fmt::print("{} frame {}: {} points; largest differences: position {:.2g} of the diagonal, normal {:.2g}, "
                   "geometric normal {:.2g}, albedo {:.2g}, view depth {:.2g} relative\n",
                   scatter, frame, a.size(), position, normal, geometric, albedo, depth);
        EXPECT_LE(position, 1e-6);
        EXPECT_LE(normal, 1e-6);
        EXPECT_LE(geometric, 1e-6);
        EXPECT_LE(albedo, 1e-6);
        EXPECT_LE(depth, 1e-6);
        EXPECT_EQ(LargestDifference(a.ndcX, b.ndcX) + LargestDifference(a.ndcY, b.ndcY), 0.0);
        EXPECT_EQ(LargestDifference(a.lensX, b.lensX) + LargestDifference(a.lensY, b.lensY), 0.0);
        EXPECT_EQ(LargestDifference(a.weight, b.weight), 0.0);
        // Both quads seen; the texture and the vertex colours read.
        std::set<float> texturedRed, colouredBlue;
        for (std::size_t i = 0; i < a.size(); ++i)
            (a.position[2][i] > -0.01f ? texturedRed : colouredBlue).insert(a.albedo[a.position[2][i] > -0.01f ? 0 : 2][i]);
        EXPECT_GT(texturedRed.size(), 20u) << "the texture's red varies over the textured quad";
        EXPECT_GT(colouredBlue.size(), 20u) << "the vertex colours' blue varies over the second quad";
        // And so the projected points agree too.
        double amplitude = 0.0;
        for (std::size_t i = 0; i < a.size(); ++i)
            Grow(amplitude, std::abs(double(device.hologram.amplitude[i]) - double(host.hologram.amplitude[i])));
        EXPECT_LE(amplitude, 1e-6);
    }
}

TEST(VulkanSurface, DevicePointsEqualTheHostsFromTheSameHits) {
    HOLO_SKIP_UNDER_ASAN();
    ExpectDevicePointsEqualTheHosts("raycast");
    ExpectDevicePointsEqualTheHosts("gbuffer");
    ExpectDevicePointsEqualTheHosts("viewports:2");
}

// The shading reads the points PrimaryPoints left on the device: nothing uploaded
// (shade_points_uploaded absent), and the same radiances, bit for bit, as the same points
// uploaded (deviceCopy 0: the host changed them, as far as the device knows) and as the
// host's own points from the same hits (HOLO_VULKAN_HOST_SURFACES=1).
TEST(VulkanSurface, ShadingReadsThePointsWhereTheyAre) {
    HOLO_SKIP_UNDER_ASAN();
    const PointPipeline gpu(AttributeScene(), SmallRunOptions({"render.points=3000", "render.rays=\"gpu\""}), LoadOptions{false});
    DeviceRays* rays = gpu.GpuRays();
    if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    const FramePoints frame = gpu.Frame(0);
    ASSERT_NE(frame.scene.deviceCopy, 0u);
    ScenePoints kept = frame.scene, uploaded = frame.scene;
    uploaded.deviceCopy = 0;
    Stats keptStats, uploadedStats;
    rays->Shade(gpu.GetLighting(), kept, &keptStats);
    rays->Shade(gpu.GetLighting(), uploaded, &uploadedStats);
    EXPECT_EQ(keptStats.counters.count("shade_points_uploaded"), 0u);
    EXPECT_EQ(uploadedStats.counters["shade_points_uploaded"], int64_t(frame.scene.size()));
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < kept.size(); ++i) ASSERT_EQ(kept.radiance[k][i], uploaded.radiance[k][i]) << i;
    // Both as the host's points from the same hits shade.
    FramePoints host;
    {
        testing::ScopedEnvironment hostSurfaces("HOLO_VULKAN_HOST_SURFACES", "1");
        host = gpu.Frame(0);
    }
    ASSERT_EQ(host.scene.size(), kept.size());
    for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < kept.size(); ++i) ASSERT_EQ(kept.radiance[k][i], host.scene.radiance[k][i]) << i;
    // The upload replaced the device's points: a third shading of the kept ones uploads them.
    Stats again;
    rays->Shade(gpu.GetLighting(), kept, &again);
    EXPECT_EQ(again.counters["shade_points_uploaded"], int64_t(frame.scene.size()));
}

// The frame without the host's copy of the scene points (PointPipeline::Frame with
// HostPoints::Hologram): the scene points stay on the device (empty on the
// host, deviceCopy set, nothing read back; the shadow rays counted on the device, the same
// number), and the hologram points, disk radii and the occlusion masks of the device's points
// equal, bit for bit, those of the frame with the copy.
TEST(VulkanSurface, FrameWithoutHostScenePointsKeepsThemOnTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    const RunOptions o = SmallRunOptions({"render.points=3000", "render.rays=\"gpu\""});
    const PointPipeline gpu(AttributeScene(), o, LoadOptions{false});
    DeviceRays* rays = gpu.GpuRays();
    if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    for (int f = 0; f < 2; ++f) {
        const OcclusionSettings settings = testing::OcclusionSettingsFor(o, gpu, uint64_t(f));
        FramePoints with, without;
        std::vector<uint16_t> withMasks, withoutMasks;
        PointStats withStats;
        gpu.Frame(f, with, &withStats);
        rays->FrameSegmentMasks(with, settings, withMasks, nullptr);
        PointStats stats;
        gpu.Frame(f, without, &stats, HostPoints::Hologram);
        rays->FrameSegmentMasks(without, settings, withoutMasks, nullptr);
        EXPECT_TRUE(without.scene.empty());
        EXPECT_NE(without.scene.deviceCopy, 0u);
        EXPECT_EQ(stats.pointsReadBack, 0u);
        EXPECT_EQ(withStats.pointsReadBack, with.scene.size());
        // The shadow rays summed on the device (the projection's workgroups) as on the host.
        EXPECT_EQ(stats.shadowRays, withStats.shadowRays);
        EXPECT_GT(stats.shadowRays, 0u);
        ASSERT_EQ(with.size(), with.scene.size());
        ASSERT_EQ(without.size(), with.size());
        ASSERT_GT(with.size(), 500u);
        const HologramPoints &a = with.hologram, &b = without.hologram;
        for (std::size_t i = 0; i < a.size(); ++i) {
            ASSERT_EQ(a.x[i], b.x[i]) << i;
            ASSERT_EQ(a.y[i], b.y[i]) << i;
            ASSERT_EQ(a.depth[i], b.depth[i]) << i;
            ASSERT_EQ(a.amplitude[i], b.amplitude[i]) << i;
            ASSERT_EQ(a.phase[i], b.phase[i]) << i;
            ASSERT_EQ(a.channel[i], b.channel[i]) << i;
            ASSERT_EQ(with.diskRadius[i], without.diskRadius[i]) << i;
        }
        EXPECT_EQ(withMasks, withoutMasks);
    }
}

// The raycast's and the gbuffer's rays left recorded where the host keeps none of their points
// (DeviceRays::PrimaryPoints without hostPoints): the frame's shading and projection join them,
// one submission instead of two, with the same hologram points bit for bit, the same shadow
// rays and the primary rays timed there (gpu_scatter); and a call that does not join them
// (Shade of those points) submits them first, the points' count then the device's hits.
TEST(VulkanSurface, RecordedRaysJoinTheShadingOrGoFirst) {
    HOLO_SKIP_UNDER_ASAN();
    for (const std::string scatter : {"raycast", "gbuffer"}) {
        const RunOptions o = SmallRunOptions(
            {"render.points=3000", "render.rays=\"gpu\"", fmt::format("render.scatter=\"{}\"", scatter)});
        const PointPipeline gpu(AttributeScene(), o, LoadOptions{false});
        DeviceRays* rays = gpu.GpuRays();
        if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
        FramePoints with, without;
        PointStats withStats, stats;
        uint64_t before = rays->Submissions();
        gpu.Frame(0, with, &withStats);
        EXPECT_EQ(rays->Submissions() - before, 2u) << scatter << ": the points read back, then shaded and projected";
        before = rays->Submissions();
        gpu.Frame(0, without, &stats, HostPoints::Hologram);
        EXPECT_EQ(rays->Submissions() - before, 1u) << scatter << ": the rays, the shading and the projection in one";
        EXPECT_TRUE(without.scene.empty());
        ASSERT_EQ(without.size(), with.size());
        ASSERT_GT(with.size(), 500u);
        EXPECT_EQ(stats.points, withStats.points);
        EXPECT_EQ(stats.shadowRays, withStats.shadowRays);
        for (std::size_t i = 0; i < with.size(); ++i) {
            ASSERT_EQ(with.hologram.x[i], without.hologram.x[i]) << i;
            ASSERT_EQ(with.hologram.depth[i], without.hologram.depth[i]) << i;
            ASSERT_EQ(with.hologram.amplitude[i], without.hologram.amplitude[i]) << i;
            ASSERT_EQ(with.hologram.channel[i], without.hologram.channel[i]) << i;
        }
        if (withStats.gpuScatterMs > 0.0) {
            EXPECT_GT(stats.gpuScatterMs, 0.0) << "timed in the joined submission";
        }

        // Recorded, then a call that does not join them.
        Scatterer scatterer(gpu.GetScene(), gpu.Tracer(), gpu.GetCamera(), gpu.GetLighting(), o.render, o.slm);
        scatterer.UseDeviceRays(rays);
        ScenePoints recorded;
        before = rays->Submissions();
        scatterer.Scatter(0, o.render.points, recorded, nullptr, false);
        EXPECT_EQ(rays->Submissions(), before) << scatter << ": recorded, not yet submitted";
        EXPECT_TRUE(recorded.empty());
        EXPECT_NE(recorded.deviceCopy, 0u);
        Stats shadeStats;
        const ShadeStats shaded = rays->Shade(gpu.GetLighting(), recorded, &shadeStats);
        EXPECT_EQ(rays->Submissions() - before, 2u) << scatter << ": the rays submitted first, then the shading";
        EXPECT_EQ(shaded.shadowRays, withStats.shadowRays) << "the same points, their count the device's hits";
        if (withStats.gpuScatterMs > 0.0) {
            EXPECT_GT(shadeStats.milliseconds["gpu_scatter"], 0.0);
        }
    }
}

// Frame f of `gpu` with the device's viewports:K draw (HostPoints::None; the hologram points
// downloaded after, where they stayed on the device) and with the host's draw from the views
// read back (HOLO_VULKAN_HOST_SURFACES=1, HostPoints::All): the device frame's ray
// submissions, its device copy, and whether its projection read the points back itself. From
// the second frame on the device's rays are one submission (the views, their shading, the draw
// and the projection: DrawViewPoints leaves its commands for ShadeAndProject to join; the
// first frame may grow the shading's buffers for the drawn points, then the draw is submitted
// by itself), and both count the same shadow rays.
struct DeviceAndHostFrame {
    FramePoints device, host;
    PointStats deviceStats, hostStats;
    uint64_t submissions = 0, deviceCopy = 0;
    bool projectionReadBack = false;
};
DeviceAndHostFrame RunDeviceAndHostFrame(const PointPipeline& gpu, int f) {
    DeviceAndHostFrame run;
    DeviceRays* rays = gpu.GpuRays();
    const uint64_t before = rays->Submissions();
    gpu.Frame(f, run.device, &run.deviceStats, HostPoints::None);
    run.submissions = rays->Submissions() - before;
    run.deviceCopy = run.device.deviceCopy;
    run.projectionReadBack = !run.device.hologram.empty();
    if (run.device.deviceOnly) rays->DownloadFrame(run.device, nullptr, nullptr);
    const testing::ScopedEnvironment hostDraw("HOLO_VULKAN_HOST_SURFACES", "1");
    gpu.Frame(f, run.host, &run.hostStats, HostPoints::All);
    if (f > 0) {
        EXPECT_EQ(run.submissions, 1u) << "frame " << f;
    }
    EXPECT_EQ(run.deviceStats.shadowRays, run.hostStats.shadowRays) << "frame " << f;
    return run;
}

// viewports:K drawing its points on the device (DeviceRays::DrawViewPoints, viewdraw.comp:
// the blocked CDF over the views' luminance, upper_bound and weight, viewport_math.h) against
// the host's draw from the views read back (HOLO_VULKAN_HOST_SURFACES=1): two frames of
// viewports:2 and viewports:3 (an odd count: the centre view), the hologram points bit for bit
// (their amplitudes carry the draw's weights, their positions the pixels drawn), nothing of the
// views read back or uploaded on the device's side; the shadow rays the same; the second
// frame's rays in one submission (the views, their shading, the draw and the projection:
// DrawViewPoints leaves its commands for ShadeAndProject to join).
TEST(VulkanSurface, ViewportsDrawTheirPointsOnTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    for (const char* scatter : {"viewports:2", "viewports:3"}) {
        const RunOptions o = SmallRunOptions({"render.points=3000", "render.rays=\"gpu\"",
                                              fmt::format("render.scatter=\"{}\"", scatter)});
        const PointPipeline gpu(AttributeScene(), o, LoadOptions{false});
        DeviceRays* rays = gpu.GpuRays();
        if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
        for (int f = 0; f < 2; ++f) {
            SCOPED_TRACE(scatter);
            const DeviceAndHostFrame run = RunDeviceAndHostFrame(gpu, f);
            ASSERT_NE(run.deviceCopy, 0u);
            EXPECT_FALSE(run.projectionReadBack) << "the projection read the points back";
            EXPECT_EQ(run.deviceStats.pointsReadBack, 0u);
            EXPECT_EQ(run.deviceStats.shadePointsUploaded, 0u);
            EXPECT_GT(run.hostStats.shadePointsUploaded, 0u);
            ASSERT_EQ(run.device.size(), run.host.size());
            ASSERT_EQ(run.device.size(), 3000u);
            const HologramPoints &a = run.device.hologram, &b = run.host.hologram;
            for (std::size_t i = 0; i < a.size(); ++i) {
                ASSERT_EQ(a.x[i], b.x[i]) << scatter << " point " << i;
                ASSERT_EQ(a.y[i], b.y[i]) << scatter << " point " << i;
                ASSERT_EQ(a.depth[i], b.depth[i]) << scatter << " point " << i;
                ASSERT_EQ(a.amplitude[i], b.amplitude[i]) << scatter << " point " << i;
                ASSERT_EQ(a.phase[i], b.phase[i]) << scatter << " point " << i;
                ASSERT_EQ(a.channel[i], b.channel[i]) << scatter << " point " << i;
            }
        }
    }
}

// viewports:K without light in any view (scene.ambient 0, the one light at intensity 0): the
// host draws no point, and so does the device, whose draw joined the projection (the total
// read after their one submission): both frames empty, on the device's copy too, the shadow
// rays the host's.
TEST(VulkanSurface, ViewportsWithoutLightDrawNoPointOnTheDevice) {
    HOLO_SKIP_UNDER_ASAN();
    const RunOptions o = SmallRunOptions(
        {"render.points=3000", "render.rays=\"gpu\"", "render.scatter=\"viewports:2\"", "scene.ambient=[0,0,0]",
         "scene.lights=[{type=\"directional\", direction=[0,0,-1], intensity=0.0}]"});
    const PointPipeline gpu(AttributeScene(), o, LoadOptions{false});
    DeviceRays* rays = gpu.GpuRays();
    if (!rays) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    for (int f = 0; f < 2; ++f) {
        const DeviceAndHostFrame run = RunDeviceAndHostFrame(gpu, f);
        EXPECT_EQ(run.host.Count(), 0u) << "frame " << f;
        EXPECT_EQ(run.device.Count(), 0u) << "frame " << f;
        EXPECT_EQ(run.deviceCopy, 0u) << "frame " << f;
        EXPECT_EQ(run.deviceStats.points, 0u) << "frame " << f;
    }
}

// The mesh follows DeviceRays::UpdateScene: after the quads move (a refit) and their colours
// and the texture change, the device's surface points are the host's StoreHit of the new
// scene from the same hits, bit for bit, and Embree's of the new scene for >= 99.9%.
TEST(VulkanSurface, PointsFollowTheSceneAfterUpdateScene) {
    HOLO_SKIP_UNDER_ASAN();
    const Scene before = AttributeScene();
    std::string why;
    std::unique_ptr<DeviceRays> rays = MakeDeviceRays(before, why);
    if (!rays) GTEST_SKIP() << "no GPU rays: " << why;
    Scene after = before;
    for (std::size_t i = 0; i < after.positions.size(); i += 3) after.positions[i] += 0.05f;  // x (the padding float too)
    for (float& c : after.colors) c = 1.0f - 0.5f * c;
    for (uint8_t& b : after.textures[0].srgb) b = uint8_t(255 - b);
    rays->UpdateScene(after);
    const RunOptions o = SmallRunOptions({"render.points=3000"});
    const Camera camera = ResolveCamera(after, o.scene, o.slm);
    const Lighting lighting = MakeLighting(after, o.scene, camera);
    const RayTracer tracer(after);
    Scatterer scatterer(after, tracer, camera, lighting, o.render, o.slm), cpuScatterer(after, tracer, camera, lighting, o.render, o.slm);
    scatterer.UseDeviceRays(rays.get());
    const ScenePoints device = scatterer.Scatter(0, 3000);
    ScenePoints host;
    {
        testing::ScopedEnvironment hostSurfaces("HOLO_VULKAN_HOST_SURFACES", "1");
        host = scatterer.Scatter(0, 3000);
    }
    ASSERT_EQ(device.size(), host.size());
    ASSERT_GT(device.size(), 500u);
    EXPECT_NE(device.deviceCopy, 0u);
    EXPECT_EQ(LargestDifference(device.position, host.position), 0.0);
    EXPECT_EQ(LargestDifference(device.albedo, host.albedo), 0.0);
    EXPECT_EQ(LargestDifference(device.normal, host.normal), 0.0);
    // And they are the new scene's as Embree finds them (the old mesh's would be 0.05 off in x,
    // their colours inverted), for at least 99.9% of them.
    const ScenePoints cpu = cpuScatterer.Scatter(0, 3000);
    ASSERT_EQ(cpu.size(), device.size());
    const double diagonal = after.ComputeBounds().Diagonal();
    std::size_t close = 0;
    for (std::size_t i = 0; i < cpu.size(); ++i) {
        double d = 0.0, e = 0.0;
        for (int k = 0; k < 3; ++k) {
            Grow(d, std::abs(double(device.position[k][i]) - double(cpu.position[k][i])));
            Grow(e, std::abs(double(device.albedo[k][i]) - double(cpu.albedo[k][i])));
        }
        close += d <= 1e-5 * diagonal && e <= 1e-5;
    }
    EXPECT_GE(double(close) / double(cpu.size()), 0.999);
}

// Against the CPU's Embree on the same scene and seed: the same number of points, position
// within 1e-5 of the diagonal, albedo within 1e-5, the same channel and the amplitude (the
// shading's) within 1e-5 relative for at least 99.9% (the two ray tracers' barycentrics
// differ in the last bits, and a shadow ray may graze an edge).
TEST(VulkanSurface, DevicePointsMatchTheCpu) {
    HOLO_SKIP_UNDER_ASAN();
    const PointPipeline gpu(AttributeScene(), SmallRunOptions({"render.points=4000", "render.rays=\"gpu\""}), LoadOptions{false});
    if (!gpu.GpuRays()) GTEST_SKIP() << "no GPU rays (the run said why on stderr)";
    const PointPipeline cpu(AttributeScene(), SmallRunOptions({"render.points=4000"}), LoadOptions{false});
    const FramePoints a = gpu.Frame(0), b = cpu.Frame(0);
    ASSERT_EQ(a.scene.size(), b.scene.size());
    ASSERT_NE(a.scene.deviceCopy, 0u);
    const double diagonal = cpu.GetScene().ComputeBounds().Diagonal();
    std::size_t close = 0;
    double worstPosition = 0.0, worstAlbedo = 0.0;
    for (std::size_t i = 0; i < a.scene.size(); ++i) {
        double d = 0.0, e = 0.0;
        for (int k = 0; k < 3; ++k) {
            Grow(d, std::abs(double(a.scene.position[k][i]) - double(b.scene.position[k][i])));
            Grow(e, std::abs(double(a.scene.albedo[k][i]) - double(b.scene.albedo[k][i])));
        }
        Grow(worstPosition, d / diagonal);
        Grow(worstAlbedo, e);
        const double amplitude = std::abs(double(a.hologram.amplitude[i]) - double(b.hologram.amplitude[i]));
        close += d <= 1e-5 * diagonal && e <= 1e-5 && a.hologram.channel[i] == b.hologram.channel[i] &&
                 amplitude <= 1e-5 * double(b.hologram.amplitude[i]);
    }
    const double share = double(close) / double(a.scene.size());
    fmt::print("{} points: {:.6f} agree; largest position error {:.2g} of the diagonal, albedo {:.2g}\n",
               a.scene.size(), share, worstPosition, worstAlbedo);
    EXPECT_GE(share, 0.999);
}

}  // namespace
}  // namespace holo
