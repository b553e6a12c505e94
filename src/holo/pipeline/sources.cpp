#include "holo/pipeline/sources.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <memory>

#include <fmt/format.h>

#include "holo/core/builtin_points.h"
#include "holo/gpu/device_rays.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/io/hologram_ply.h"
#include "holo/pipeline/hologram.h"
#include "holo/project/pipeline.h"
#include "holo/splat/occlusion.h"
#include "holo/util/error.h"

namespace holo {

PointSource MakePointSource(const RunOptions& options, const std::string& input) {
    if (input == "builtin") {
        // New random phases every frame: time multiplexing averages the speckle.
        auto storage = std::make_shared<HologramPoints>();
        return [options, storage](int frame, Stats&) {
            *storage = BuiltinPoints(options, options.render.seed * 1000003ull + uint64_t(frame));
            return SplatInput{storage.get(), nullptr};
        };
    }
    if (!input.empty()) return FixedPoints(ReadHologramPly(input, options.hologram.wrpDistance));
    // The scene: loaded once (the demo scene when scene.file is empty), points per frame.
    return ScenePointSource(std::make_shared<PointPipeline>(options));
}

#if !HOLO_HAVE_VULKAN
std::unique_ptr<DeviceRays> MakeDeviceRays(const Scene&, std::string& why) {
    why = "this holo was built without the Vulkan backend (HOLO_VULKAN=OFF)";
    return nullptr;
}

void SetVulkanCacheRoot(const std::string&) {}

void SetVulkanDevice(const std::string&) {}

std::vector<GpuDeviceInfo> ListVulkanDevices(const std::string&, std::optional<std::size_t>& chosen,
                                             std::string& why) {
    chosen = std::nullopt;
    why = "this holo was built without the Vulkan backend (HOLO_VULKAN=OFF)";
    return {};
}
#endif

PointSource ScenePointSource(std::shared_ptr<const PointPipeline> pipeline) {
    auto frame = std::make_shared<FramePoints>();
    auto masks = std::make_shared<std::vector<uint16_t>>();
    // Set once a download says every frame will be downloaded (the backend never reads the
    // device's points): from then on the points come with their projection instead, the
    // rays' one submission bringing them (HostPoints::Hologram).
    auto hostEveryFrame = std::make_shared<std::atomic<bool>>(false);
    return [pipeline, frame, masks, hostEveryFrame](int f, Stats& stats) {
        const RunOptions& o = pipeline->Options();
        DeviceRays* gpuRays = pipeline->GpuRays();
        const uint64_t submissions = gpuRays ? gpuRays->Submissions() : 0;
        // The occlusion rays: on the GPU in the projection's submission (JoinedOcclusion),
        // else below.
        auto joined = std::make_shared<JoinedOcclusion>();
        joined->settings = pipeline->FrameOcclusion(uint64_t(f));
        joined->masks = masks.get();
        auto pointStats = std::make_shared<PointStats>();
        // Nothing here reads the points: the GPU's rays may keep them on the device, for the
        // splat to read them there or to download them (SplatInput::download), and may leave
        // their submission unwaited until the splat is recorded (SplatInput::finish).
        const HostPoints host = hostEveryFrame->load() ? HostPoints::Hologram : HostPoints::NoneLater;
        pipeline->Frame(f, *frame, pointStats.get(), host, o.render.occlusion ? joined.get() : nullptr);
        const bool weighted = o.render.occlusion && o.render.visibilityWeight &&
                              (o.render.scatterMethod == ScatterMethod::Raycast ||
                               o.render.scatterMethod == ScatterMethod::Viewports);
        // The frame's point figures into `stats`, and the occlusion rays where they did not join
        // the projection.
        auto account = [pipeline, frame, masks, joined, pointStats, submissions](Stats& stats) {
            const PointStats& p = *pointStats;
            DeviceRays* gpuRays = pipeline->GpuRays();
            stats.AddTime("scatter", p.scatterMs);
            stats.AddTime("shade", p.shadeMs);
            if (p.gpuScatterMs > 0.0) stats.AddTime("gpu_scatter", p.gpuScatterMs);
            if (p.gpuShadeMs > 0.0) stats.AddTime("gpu_shade", p.gpuShadeMs);
            if (p.gpuProjectMs > 0.0) stats.AddTime("gpu_project", p.gpuProjectMs);
            // Where the shading's and the occlusion's rays ran (render.rays): "cpu" or the GPU's
            // name; and each point stage (timings.json "stage_devices"): the surface scatterer
            // casts no rays; the projection (channels, depth remap) runs where the shading does.
            const std::string rays = gpuRays ? gpuRays->DeviceName() : "cpu";
            stats.labels["rays_device"] = rays;
            const RenderOptions& render = pipeline->Options().render;
            stats.labels["device_scatter"] = render.scatterMethod == ScatterMethod::Surface ? "cpu" : rays;
            stats.labels["device_shade"] = rays;
            stats.labels["device_project"] = rays;
            if (render.occlusion) stats.labels["device_occlusion"] = rays;
            stats.AddTime("project", p.projectMs);
            stats.Count("rays", int64_t(p.rays));
            stats.Count("shadow_rays", int64_t(p.shadowRays));
            if (p.shadePointsUploaded) stats.Count("shade_points_uploaded", int64_t(p.shadePointsUploaded));
            if (p.pointsReadBack) stats.Count("surface_points_read_back", int64_t(p.pointsReadBack));
            if (p.hologramPointsReadBack)
                stats.Count("hologram_points_read_back", int64_t(p.hologramPointsReadBack));
            if (render.occlusion) {
                OcclusionStats occlusion = joined->stats;
                if (joined->cast) {
                    stats.AddTime("occlusion", p.occlusionMs);
                    if (p.gpuOcclusionMs > 0.0) stats.AddTime("gpu_occlusion", p.gpuOcclusionMs);
                } else {
                    ScopedTimer timer(&stats, "occlusion");
                    occlusion = gpuRays ? gpuRays->FrameSegmentMasks(*frame, joined->settings, *masks, &stats)
                                        : ComputeSegmentMasks(pipeline->Tracer(), frame->camera, frame->scene,
                                                              frame->hologram.channel.data(), joined->settings, *masks);
                }
                stats.Count("occlusion_rays", int64_t(occlusion.rays));
                stats.Count("segments_culled", int64_t(occlusion.segmentsCulled));
            }
            // The rays' submissions this frame (DeviceRays::Submissions).
            if (gpuRays) stats.Count("ray_submissions", int64_t(gpuRays->Submissions() - submissions));
        };
        // The points (and masks) as the host then holds them; with `download` set, on the device only.
        auto input = [frame, masks, occluded = o.render.occlusion, weighted] {
            return SplatInput{&frame->hologram, occluded ? masks->data() : nullptr, frame->deviceCopy, weighted};
        };
        auto onDevice = [&] {
            SplatInput in = input();
            in.segmentMasks = nullptr;
            in.deviceOnly = frame->deviceOnly;
            in.deviceMasks = o.render.occlusion;
            in.download = [pipeline, frame, masks, input, hostEveryFrame, occluded = o.render.occlusion,
                           weighted](Stats& s, bool everyFrame) {
                if (everyFrame) hostEveryFrame->store(true);
                DeviceRays* rays = pipeline->GpuRays();
                const uint64_t before = rays->Submissions();
                if (frame->deviceOnly) rays->DownloadFrame(*frame, occluded ? masks.get() : nullptr, &s);
                s.Count("ray_submissions", int64_t(rays->Submissions() - before));  // the download's
                if (weighted) ApplyVisibilityWeights(*masks, frame->hologram.amplitude);
                return input();
            };
            return in;
        };
        if (frame->projectionPending) {
            // The rays still at work on the device: the splat is recorded meanwhile, then this
            // waits for them (PointPipeline::FinishFrame) and counts the frame.
            SplatInput in = onDevice();
            in.finish = [pipeline, frame, joined, pointStats, account](Stats& s) {
                pipeline->FinishFrame(*frame, pointStats.get(), joined.get());
                account(s);
                s.Count("rays_unwaited", 1);  // the frames whose splat was recorded beside their rays
                return frame->Count();
            };
            return in;
        }
        account(stats);
        if (frame->deviceOnly) return onDevice();
        // The weights change the host's amplitudes only: a backend that reads the device's
        // copy applies them there (SplatInput::visibilityWeighted).
        if (weighted) ApplyVisibilityWeights(*masks, frame->hologram.amplitude);
        return input();
    };
}

void CheckMemoryNeed(double bytes, const std::string& what) {
    double have = 0.0;
    if (const char* limit = std::getenv("HOLO_MEMORY_BYTES"); limit && *limit) {
        have = std::strtod(limit, nullptr);
    } else {
        long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
        if (pages > 0 && pageSize > 0) have = double(pages) * double(pageSize);
    }
    if (have > 0.0 && !(bytes <= 0.8 * have))
        ThrowInput("{}: needs about {:.1f} GiB ({:.0f} bytes), this machine has {:.1f} GiB", what, bytes / (1 << 30),
                   bytes, have / (1 << 30));
}

void CheckMemory(const RunOptions& options) {
    CheckMemoryNeed(double(EstimateFrameBytes(options)),
                    fmt::format("render.points = {} at {} x {}", options.render.points, options.slm.width,
                                options.slm.height));
}

double EstimatePointBytes(const RunOptions& options) {
    // Scene points, hologram points, shading and the PLY columns: ~200 bytes a point, as render.
    return double(options.render.points) * 200.0;
}

double EstimateFieldBytes(const RunOptions& options) {
    WrpLayout layout = ChooseWrpLayout(options);
    double grid = double(layout.grid.width) * double(layout.grid.height);
    // The WRP, the FFT's transfer function and work plane (complex64 each), and the output.
    return grid * 8.0 * 3.0 + double(options.slm.width) * double(options.slm.height) * 8.0;
}

double EstimateReconstructBytes(const RunOptions& options, std::size_t frames, std::size_t focusPlanes) {
    double slm = double(options.slm.width) * double(options.slm.height);
    // Decoded phase frames (float), a 2x-padded complex grid with its transfer function per
    // channel, and three float planes per focus distance (plus the display copy).
    return slm * 4.0 * double(frames) + 3.0 * 4.0 * slm * 8.0 * 2.0 + double(focusPlanes + 1) * 3.0 * slm * 4.0;
}

}  // namespace holo
