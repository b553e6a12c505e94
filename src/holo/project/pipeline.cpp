#include "holo/project/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "holo/gpu/device_rays.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/splat/pointfield.h"

namespace holo {
namespace {

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// render.rays: "cpu", or "auto" with the CPU backend, keep Embree; otherwise the GPU's rays
// where the device can trace them, else Embree with one line saying why.
std::shared_ptr<DeviceRays> ChooseGpuRays(const RunOptions& o, const Scene& scene) {
    const RayDevice want = o.render.rays;
    if (want == RayDevice::Cpu || (want == RayDevice::Auto && o.render.backend != RenderBackend::Vulkan))
        return nullptr;
    std::string why;
    SetVulkanCacheRoot(o.propagate.cacheDir);  // the rays' pipelines may be the device's first
    SetVulkanDevice(o.render.device);           // a value naming no device: exit 2, not Embree
    std::shared_ptr<DeviceRays> rays = MakeDeviceRays(scene, why);
    if (!rays)
        fmt::print(stderr, "holo: render.rays = \"{}\": {}; the rays run on the CPU (Embree)\n",
                   want == RayDevice::Gpu ? "gpu" : "auto", why);
    return rays;
}

}  // namespace

PointPipeline::PointPipeline(const RunOptions& options, const LoadOptions& load)
    : PointPipeline(LoadSceneFor(options.scene, load), options, load) {}

PointPipeline::PointPipeline(Scene scene, const RunOptions& options, const LoadOptions& load)
    : options_(options), load_(load), scene_(std::move(scene)) {
    camera_ = ResolveCamera(scene_, options_.scene, options_.slm);
    lighting_ = MakeLighting(scene_, options_.scene, camera_);
    int threads = options_.render.threads > 0 ? options_.render.threads : tbb::task_arena::automatic;
    arena_ = std::make_unique<tbb::task_arena>(threads);
    arena_->execute([&] {
        tracer_ = std::make_unique<RayTracer>(scene_);
        scatterer_ =
            std::make_unique<Scatterer>(scene_, *tracer_, camera_, lighting_, options_.render, options_.slm);
    });
    gpuRays_ = ChooseGpuRays(options_, scene_);
    scatterer_->UseDeviceRays(gpuRays_.get());
}

PointPipeline::~PointPipeline() = default;

void PointPipeline::Warn(const std::string& message) const {
    if (load_.printWarnings) fmt::print(stderr, "holo: warning: {}\n", message);
}

OcclusionSettings PointPipeline::FrameOcclusion(uint64_t frame) const {
    OcclusionSettings settings;
    settings.seed = options_.render.seed;
    settings.frame = frame;
    settings.bias = lighting_.shadowBias;
    settings.coneRadius = OcclusionConeRadii(options_.slm, options_.hologram.radiusScale);
    return settings;
}

FramePoints PointPipeline::Frame(int frame, PointStats* stats) const {
    FramePoints out;
    Frame(frame, out, stats);
    return out;
}

void PointPipeline::Frame(int frame, FramePoints& out, PointStats* stats, HostPoints host,
                          JoinedOcclusion* occlusion) const {
    out.frame = frame;
    out.camera = camera_;
    out.deviceCopy = 0;
    out.deviceOnly = 0;
    PointStats local;
    arena_->execute([&] {
        auto start = std::chrono::steady_clock::now();
        ScatterStats scatterStats;
        scatterer_->Scatter(frame, options_.render.points, out.scene, &scatterStats, host == HostPoints::All);
        local.scatterMs = MillisecondsSince(start);
        local.rays = scatterStats.rays;
        local.shadowRays = scatterStats.shadowRays;
        local.samples = scatterStats.samples;
        local.gpuScatterMs = scatterStats.gpuScatterMs;
        local.gpuShadeMs = scatterStats.gpuShadeMs;  // viewports:K shades its views itself
        local.pointsReadBack = scatterStats.pointsReadBack;
        local.shadePointsUploaded = scatterStats.shadePointsUploaded;

        // With the GPU's rays the shading and the projection run there back to back, the
        // projection on the shading's copy of the points (docs/gpu.md); else on the host.
        start = std::chrono::steady_clock::now();
        if (gpuRays_) {
            Stats device;
            const bool hostPoints = host == HostPoints::All || host == HostPoints::Hologram;
            const ShadeStats shading =
                gpuRays_->ShadeAndProject(lighting_, out, ProjectConstantsOf(options_, frame), &device, hostPoints,
                                          occlusion, host == HostPoints::NoneLater);
            AddDeviceProjection(local, device, shading, MillisecondsSince(start));
        } else {
            if (!out.scene.shaded) local.shadowRays += Shade(*tracer_, lighting_, out.scene).shadowRays;
            local.shadeMs = MillisecondsSince(start);
            start = std::chrono::steady_clock::now();
            AssignAndProject(out, options_);
            local.projectMs = MillisecondsSince(start);
        }
    });
    // The GPU's rays still at work: their counts and the checks wait for FinishFrame.
    if (out.projectionPending) {
        if (stats) *stats = local;
        return;
    }
    FrameDone(frame, out, local);
    if (stats) *stats = local;
}

void PointPipeline::FinishFrame(FramePoints& out, PointStats* stats, JoinedOcclusion* occlusion) const {
    if (!out.projectionPending) return;
    PointStats local = stats ? *stats : PointStats{};
    const auto start = std::chrono::steady_clock::now();
    Stats device;
    const ShadeStats shading = gpuRays_->FinishProjection(out, &device, occlusion);
    AddDeviceProjection(local, device, shading, MillisecondsSince(start));
    // Points that came back with it (a failed check, no light): checked as the splat checks
    // the host's, which it did not read.
    if (!out.hologram.empty()) CheckHologramPoints(out.hologram);
    FrameDone(out.frame, out, local);
    if (stats) *stats = local;
}

// A GPU projection's device figures (ShadeAndProject's or FinishProjection's `device` stats and
// ShadeStats) added to `local`, over `both` ms of the host's: the projection's part (its
// dispatch and read-back) as the call timed it, the rest the shading's; of the projection's,
// the device's time of the occlusion rays that joined it is theirs.
void PointPipeline::AddDeviceProjection(PointStats& local, Stats& device, const ShadeStats& shading, double both) {
    local.hologramPointsReadBack += uint64_t(device.counters["hologram_points_read_back"]);
    local.shadowRays += shading.shadowRays;
    local.gpuScatterMs += device.milliseconds["gpu_scatter"];  // the primary rays, where they joined
    local.gpuShadeMs += device.milliseconds["gpu_shade"];
    local.gpuProjectMs += device.milliseconds["gpu_project"];
    local.shadePointsUploaded += uint64_t(device.counters["shade_points_uploaded"]);
    const double occlusionMs = device.milliseconds["gpu_occlusion"];
    local.gpuOcclusionMs += occlusionMs;
    const double project = std::min(device.milliseconds["project"], both);
    const double occlusion = std::min(occlusionMs, project);
    local.occlusionMs += occlusion;
    local.projectMs += project - occlusion;
    local.shadeMs += both - project;
}

// The frame's point count, and its warnings: no point, or every point black.
void PointPipeline::FrameDone(int frame, const FramePoints& out, PointStats& local) const {
    local.points = out.Count();

    // Never a silent black hologram. Points left on the device have light: its projection
    // brings a frame without any back (DeviceRays::ShadeAndProject).
    if (out.Count() == 0 && options_.render.points > 0 && !warnedEmpty_.exchange(true))
        Warn(fmt::format(
            "{}: no sample of frame {} hit the scene (render.scatter = {}): is the camera looking at it?",
            scene_.source, frame, options_.render.scatter));
    if (!out.hologram.empty() && !warnedBlack_.load()) {
        bool black = true;
        for (float a : out.hologram.amplitude)
            if (a > 0.0f) {
                black = false;
                break;
            }
        if (black && !warnedBlack_.exchange(true))
            Warn(fmt::format(
                "{}: every point of frame {} is black (no light reaches them and scene.ambient is 0?)",
                scene_.source, frame));
    }
}

}  // namespace holo
