// The rays on the Vulkan device (device_rays.h), against VulkanAccel's top level. Occlusion:
// the points' positions, culling normals and channels are packed on the host
// (GpuOcclusionPoint), one ray-tracing dispatch casts the 16 rays of each point
// (shaders/occlusion.rgen) and the masks are read back. Shading: positions, normals and
// albedos go up (GpuShadePoint), the lights with them, one dispatch (shaders/shade.rgen)
// casts each point's shadow rays and the radiances come back. Primary rays: the camera and
// the sampling's parameters go up (GpuPrimaryFrame, the foveated CDF table), one dispatch
// (shaders/primary.rgen) makes and traces the rays and their samples and hits come back.
// Projection: after the shading, one compute dispatch (shaders/project.comp) reads the
// shading's buffers where they are and the projected points come back.
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <mutex>
#include <string>
#include <vector>

#include "holo/gpu/device_rays.h"
#include "holo/gpu/gpu_rays.h"
#include "holo/gpu/vulkan_accel.h"
#include "holo/gpu/vulkan_context.h"
#include "holo/gpu/vulkan_disk_cache.h"
#include "holo/scatter/viewport_math.h"
#include "holo/shade/shade_math.h"
#include "holo/util/error.h"
#include "holo/util/random.h"

namespace holo {
namespace {

constexpr uint32_t kLaunchWidth = 16384;
constexpr uint32_t kScanBlock = 2048;  // scan.comp's values per workgroup, and its blocks at most
constexpr uint32_t kMaxGroupsX = 65535;

// A name for a copy of points on a device (ScenePoints::deviceCopy, FramePoints::deviceCopy):
// unique across devices, never 0.
uint64_t NewDeviceCopy() {
    static std::atomic<uint64_t> copies{0};
    return ++copies;
}
// Storage buffers, some copied out to their host-visible twins (VulkanRays::Finish).
constexpr VkBufferUsageFlags kStorage =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

class VulkanRays final : public DeviceRays {
  public:
    VulkanRays(VulkanContext& context, const Scene& scene)
        : context_(context), kernel_(context.OcclusionKernel()), accel_(context, scene) {
        try {
            Create();
            UploadMesh(scene);
        } catch (...) {
            Destroy();
            throw;
        }
    }
    ~VulkanRays() override { Destroy(); }

    OcclusionStats SegmentMasks(const Camera& camera, const ScenePoints& points, const uint8_t* channels,
                                const OcclusionSettings& settings, std::vector<uint16_t>& masks,
                                Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        masksCopy_ = 0;
        if (!points.empty()) PackOcclusionPoints(points, channels, stats);
        return CastOcclusion(camera, points.size(), settings, masks, stats);
    }

    OcclusionStats FrameSegmentMasks(const FramePoints& frame, const OcclusionSettings& settings,
                                     std::vector<uint16_t>& masks, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        const std::size_t n = PointCount(frame.scene);
        const bool onDevice = frame.deviceCopy != 0 && frame.deviceCopy == deviceCopy_ &&
                              n == deviceCopyCount_ && !VulkanHostPointsForced();
        // Points kept on the device only (PrimaryPoints without hostPoints) are read there.
        HOLO_CHECK(onDevice || frame.scene.size() == n);
        if (!onDevice && n > 0) PackOcclusionPoints(frame.scene, frame.hologram.channel.data(), stats);
        if (onDevice) Publish(false);  // the masks' buffer is about to be overwritten
        // Hologram points on the device only: so are their masks (DownloadFrame brings both).
        const bool readMasks = !(onDevice && frame.hologram.empty());
        const OcclusionStats occlusion = CastOcclusion(frame.camera, n, settings, masks, stats, readMasks);
        masksCopy_ = onDevice ? deviceCopy_ : 0;
        if (onDevice) Publish(true);
        return occlusion;
    }

    ShadeStats Shade(const Lighting& lighting, ScenePoints& points, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        return ShadeLocked(lighting, points, stats);
    }

    ShadeStats ShadeAndProject(const Lighting& lighting, FramePoints& frame, const ProjectConstants& constants,
                               Stats* stats, bool hostPoints, JoinedOcclusion* occlusion, bool later) override {
        std::lock_guard<std::mutex> guard(mutex_);
        CompleteDeferred();
        frame.projectionPending = false;
        ScenePoints& points = frame.scene;
        // PrimaryPoints' commands for these points, still recorded: the shading and the
        // projection join them (one submission), bounded by their sample count until the hits'
        // count comes back with the rest. Other points submit them first.
        // viewports:K's points drawn on the device (DrawViewPoints), shaded there, join the same way.
        const bool joined = pending_.active && points.empty() && points.deviceCopy == surfaceCopy_ &&
                            points.shaded == pending_.drawn;
        const PendingSurface pending = pending_;
        if (!joined) SubmitPending(stats);
        std::size_t n = PointCount(points);
        frame.deviceCopy = 0;
        frame.deviceOnly = 0;
        masksCopy_ = 0;
        hostPoints = hostPoints || VulkanHostPointsForced();
        // HOLO_VULKAN_HOST_POINTS=1: the occlusion rays take the host's points, packed and
        // uploaded by FrameSegmentMasks (occlusion->cast stays false).
        if (VulkanHostPointsForced()) occlusion = nullptr;
        Unpublish();
        ShadeStats shading;
        // Points on the device only: nothing of the shading comes back but its shadow rays'
        // count (shade.rgen's words).
        const bool deviceOnly = points.size() != n;
        // Shaded on the device already (viewports:K's points drawn there, DrawViewPoints): the
        // radiances are in the shading's buffer.
        const bool drawnOnDevice = points.shaded && deviceOnly && points.deviceCopy != 0 &&
                                   points.deviceCopy == surfaceCopy_ && n == surfaceCount_;
        // Shaded here: the shading and the projection in one submission (below).
        const bool shadeHere = !points.shaded && n > 0;
        if (!points.shaded) {
            CheckShadeCount(n);
            points.shaded = true;
            if (shadeHere) SetUpShade(lighting, points, n, stats);
        } else if (n > 0 && !drawnOnDevice) {
            // Shaded already (viewports:K shades its views itself): the radiances go up here.
            CheckShadeCount(n);
            GrowShade(n, lighting.lights.size());
            PackShadePoints(points, stats);
            auto* radiance = static_cast<GpuShadeResult*>(shadeResultsHost_.mapped);
            for (std::size_t p = 0; p < n; ++p) {
                for (int k = 0; k < 3; ++k) radiance[p].radiance[k] = points.radiance[k][p];
                radiance[p].rays = 0;
            }
            uploads_.push_back({shadeResultsHost_.buffer, shadeResults_.buffer, VkDeviceSize(n * sizeof(GpuShadeResult))});
        }
        const auto start = std::chrono::steady_clock::now();
        frame.hologram.resize(0);
        frame.diskRadius.resize(0);
        // The occlusion rays joined: their masks come back with the points, else stay on the device.
        std::vector<uint16_t>* masks = occlusion ? occlusion->masks : nullptr;
        if (masks) masks->clear();
        if (occlusion) {
            occlusion->cast = true;
            occlusion->stats = {};
        }
        if (n == 0) return shading;
        if (occlusion) SetUpOcclusion(frame.camera, n, occlusion->settings);
        Grow(n);  // the occlusion rays' points, which the projection writes too
        GrowProject(n);
        GpuProjectFrame g{};
        const Camera& camera = frame.camera;
        for (int k = 0; k < 3; ++k) {
            g.cameraPosition[k] = camera.position[k];
            g.cameraRight[k] = camera.right[k];
            g.cameraUp[k] = camera.up[k];
            g.cameraForward[k] = camera.forward[k];
            g.tanThetaMax[k] = constants.tanThetaMax[k];
        }
        g.tanHalfFovX = camera.TanHalfFovX();
        g.tanHalfFovY = camera.tanHalfFovY;
        g.halfWidth = constants.halfWidth;
        g.halfHeight = constants.halfHeight;
        g.dNear = constants.dNear, g.dFar = constants.dFar, g.dMin = constants.dMin, g.dMax = constants.dMax;
        g.radiusScale = constants.radiusScale;
        g.frame = constants.frame;
        g.frameKey = constants.frameKey;
        g.count = uint32_t(n);
        g.launchWidth = uint32_t(std::min<std::size_t>(n, kLaunchWidth));
        g.randomPhase = constants.randomPhase ? 1u : 0u;
        g.evenSplit = constants.evenSplit ? 1u : 0u;
        std::memcpy(projectFrame_.mapped, &g, sizeof(g));
        if (shadeHere) QueueShadeResults(n, !deviceOnly);
        if (hostPoints)
            copies_.push_back({projected_.buffer, projectedHost_.buffer, VkDeviceSize(n * sizeof(GpuProjectedPoint))});
        if (occlusion) QueueOcclusionResults(n, hostPoints && masks);
        // The shading (its end timestamped: kShadeDone) and the projection (kProjectDone, where
        // the occlusion rays follow): one submission, the primary rays' too where they joined.
        if (joined)
            RecordPendingCount(occlusion != nullptr);
        else
            Begin();
        if (shadeHere) {
            RecordShade(n);
            if (slot_.queries)
                vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, slot_.queries,
                                    kShadeDone);
            RecordBarrier(slot_.commands, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR,
                          VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
        }
        RecordDispatch(slot_.commands, *projectKernel_, projectSet_, nullptr, 0, (g.launchWidth + 63) / 64,
                       uint32_t((n + g.launchWidth - 1) / g.launchWidth));
        if (occlusion) {
            if (slot_.queries)
                vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, slot_.queries, kProjectDone);
            RecordOcclusion(n, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
        }
        const VkPipelineStageFlags last =
            occlusion ? OcclusionStage() : VkPipelineStageFlags(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
        ProjectionTail tail;
        tail.joined = joined, tail.shadeHere = shadeHere, tail.deviceOnly = deviceOnly, tail.hostPoints = hostPoints;
        tail.occlusion = occlusion != nullptr;
        tail.pending = pending;
        tail.n = n;
        tail.launchWidth = g.launchWidth;
        tail.start = start;
        tail.masks = masks;
        // `later`: the submission is not waited for here where nothing of it has to come back
        // now (the hologram points stay on the device, their count where the device finds
        // it): the splat is recorded meanwhile and FinishProjection reads the rest (docs/gpu.md
        // "The splat recorded while the rays run").
        if (later && !hostPoints && !RaysWaited()) {
            End(last);
            deviceCopy_ = frame.deviceCopy = NewDeviceCopy();
            deviceCopyCount_ = n;  // the bound until FinishProjection
            frame.deviceOnly = n;
            frame.projectionPending = true;
            if (occlusion) masksCopy_ = deviceCopy_;
            // The count where the device has it: the surface scan's total, or the draw's.
            const PendingCount count = joined && !pending.dense ? PendingCountAt() : PendingCount{};
            Publish(occlusion != nullptr, count.buffer, count.offset);
            deferred_ = DeferredProjection{true, tail, &frame};
            return shading;
        }
        Finish(last, "gpu_project", nullptr);
        return CollectProjection(tail, frame, stats, occlusion ? &occlusion->stats : nullptr, false);
    }

    ShadeStats FinishProjection(FramePoints& frame, Stats* stats, JoinedOcclusion* occlusion) override {
        std::lock_guard<std::mutex> guard(mutex_);
        CompleteDeferred();
        HOLO_CHECK(frame.projectionPending && deferredResults_.ready && deferredResults_.frame == &frame);
        frame.projectionPending = false;
        deferredResults_.ready = false;
        if (stats) stats->Merge(deferredResults_.stats);
        if (occlusion) {
            occlusion->cast = true;
            occlusion->stats = deferredResults_.occlusion;
        }
        return deferredResults_.shading;
    }

    void DownloadFrame(FramePoints& frame, std::vector<uint16_t>* masks, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        DownloadLocked(frame, masks, stats);
    }

    void Intersect(std::span<const Ray> rays, std::span<Hit> hits, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        HOLO_CHECK(rays.size() == hits.size());
        const std::size_t n = rays.size();
        if (n == 0) return;
        if (n >= (std::size_t(1) << 32)) ThrowInput("render.rays = \"gpu\": {} rays are too many at once", n);
        static_assert(sizeof(Ray) == 32, "intersect.rgen reads holo::Ray as 8 floats");
        GrowIntersect(n);
        std::memcpy(hostRays_.mapped, rays.data(), n * sizeof(Ray));
        GpuIntersectFrame frame{uint32_t(n), uint32_t(std::min<std::size_t>(n, kLaunchWidth))};
        std::memcpy(intersectFrame_.mapped, &frame, sizeof(frame));
        Trace(*intersectKernel_, intersectSet_, frame.launchWidth, n, "gpu_intersect", stats);
        const auto* results = static_cast<const GpuHit*>(hits_.mapped);
        for (std::size_t i = 0; i < n; ++i) {
            Hit& h = hits[i];
            h = Hit{};
            if (results[i].primitive == 0xffffffffu) continue;
            h.t = results[i].t;
            h.u = results[i].u;
            h.v = results[i].v;
            h.primId = results[i].primitive;
            h.geomId = 0;
        }
    }

    void PrimaryHits(const Camera& camera, const PrimaryRays& rays, std::size_t count,
                     std::vector<PrimarySample>& samples, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        samples.resize(count);
        if (count == 0) return;
        const uint32_t width = SetUpPrimary(camera, rays, count);
        copies_.push_back({primarySamples_.buffer, primarySamplesHost_.buffer, VkDeviceSize(count * sizeof(GpuPrimarySample))});
        Trace(*primaryKernel_, primarySet_, width, count, "gpu_scatter", stats);
        const auto* results = static_cast<const GpuPrimarySample*>(primarySamplesHost_.mapped);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 4096), [&](const auto& range) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                const GpuPrimarySample& g = results[i];
                PrimarySample& s = samples[i];
                s.hit = Hit{};
                if (g.hit.primitive != 0xffffffffu) {
                    s.hit.t = g.hit.t, s.hit.u = g.hit.u, s.hit.v = g.hit.v;
                    s.hit.primId = g.hit.primitive;
                    s.hit.geomId = 0;
                }
                s.ndcX = g.ndcX, s.ndcY = g.ndcY, s.weight = g.weight, s.lensX = g.lensX, s.lensY = g.lensY;
                s.dx = g.direction[0], s.dy = g.direction[1], s.dz = g.direction[2];
            }
        });
    }

    bool PrimaryPoints(const Camera& camera, const PrimaryRays& rays, std::size_t count, ScenePoints& points,
                       bool hostPoints, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(stats);
        // viewports:K's views (a pixel grid with its lenses): every pixel a point (dense).
        const bool dense = rays.pixelGrid && !rays.viewLenses.empty();
        // Beyond 2^31 samples the workgroups' slots could pass 32 bits.
        if (!meshOnDevice_ || VulkanHostSurfacesForced() || count > (std::size_t(1) << 31)) return false;
        points.shaded = false;
        points.deviceCopy = 0;
        if (count == 0) {
            points.resize(0);
            return true;
        }
        // The gbuffer's rays are its view's pixels, which its samples pick from; viewports:K's
        // are every view's pixels, each its own point.
        const std::size_t pixels =
            rays.pixelGrid && !dense ? std::size_t(rays.width) * std::size_t(rays.height) : 0;
        const std::size_t rayCount = rays.pixelGrid && !dense ? pixels : count;
        const uint32_t width = SetUpPrimary(camera, rays, rayCount);
        const std::size_t groups = (count + HOLO_SURFACE_GROUP - 1) / HOLO_SURFACE_GROUP;
        GrowShade(count, 0);
        GrowSurface(count);
        GpuSurfaceFrame frame = surfaceConstants_;
        for (int k = 0; k < 3; ++k) {
            frame.cameraPosition[k] = camera.position[k];
            frame.cameraForward[k] = camera.forward[k];
        }
        frame.count = uint32_t(count);
        frame.pixels = uint32_t(pixels);
        frame.frameKey = rays.frameKey;
        // The occlusion rays forced onto the host's points read them from `points`.
        const bool hostCopy = hostPoints || VulkanHostPointsForced();
        frame.hostCopy = hostCopy ? 1u : 0u;
        frame.dense = dense ? 1u : 0u;
        std::memcpy(surfaceFrame_.mapped, &frame, sizeof(frame));
        BindSurfaceSets();

        // The rays, the workgroups' hit counts, their scan, the points: one submission.
        Begin();
        VkCommandBuffer commands = slot_.commands;
        RecordTrace(*primaryKernel_, primarySet_, width, rayCount);
        RecordBarrier(commands, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
        const uint32_t x = uint32_t(std::min<std::size_t>(groups, kMaxGroupsX));
        const uint32_t y = uint32_t((groups + x - 1) / x);
        const uint32_t blocks = uint32_t((groups + kScanBlock - 1) / kScanBlock);
        const auto compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
        const uint32_t countPass = 0, pointPass = 1;
        if (!dense) {
            RecordDispatch(commands, *surfaceKernel_, surfaceSet_, &countPass, sizeof(countPass), x, y);
            for (uint32_t pass = 0; pass < 3; ++pass) {
                RecordBarrier(commands, compute, compute);
                const ScanPush push{uint32_t(groups), pass};
                RecordDispatch(commands, context_.ScanKernel(), scanSet_, &push, sizeof(push), pass == 1 ? 1u : blocks,
                               1);
            }
            RecordBarrier(commands, compute, compute);
        }
        RecordDispatch(commands, *surfaceKernel_, surfaceSet_, &pointPass, sizeof(pointPass), x, y);
        if (!hostCopy) {
            // Nothing comes back: the commands stay recorded for ShadeAndProject, whose shading
            // and projection join this submission, the hits' count staying on the device until
            // its end (pending_; `count` bounds it meanwhile), or for DrawViewPoints on
            // viewports:K's views (dense: `count` points).
            if (slot_.queries)
                vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, slot_.queries, kScatterDone);
            pending_ = PendingSurface{true, groups, dense};
            surfaceCopy_ = points.deviceCopy = NewDeviceCopy();
            surfaceCount_ = count;
            points.resize(0);
            return true;
        }
        Finish(compute, "gpu_scatter", stats);

        // The hits (scan.comp's total after the last workgroup's offset; dense: every sample),
        // into the host's points.
        const std::size_t n = dense ? count : static_cast<const uint32_t*>(groupOffsets_.mapped)[groups];
        HOLO_CHECK(n <= count);
        surfaceCopy_ = points.deviceCopy = NewDeviceCopy();
        surfaceCount_ = n;
        if (!hostCopy) {
            points.resize(0);  // on the device only
            return true;
        }
        if (stats) stats->Count("surface_points_read_back", int64_t(n));
        points.resize(n);
        const auto* shaded = static_cast<const GpuShadePoint*>(shadePointsHost_.mapped);
        const auto* extras = static_cast<const GpuSurfaceExtra*>(surfaceExtras_.mapped);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) {
                const GpuShadePoint& g = shaded[p];
                const GpuSurfaceExtra& e = extras[p];
                for (int k = 0; k < 3; ++k) {
                    points.position[k][p] = g.position[k];
                    points.normal[k][p] = g.normal[k];
                    points.geometricNormal[k][p] = g.geometricNormal[k];
                    points.albedo[k][p] = g.albedo[k];
                    points.radiance[k][p] = 0.0f;
                }
                points.ndcX[p] = e.ndcX, points.ndcY[p] = e.ndcY;
                points.lensX[p] = e.lensX, points.lensY[p] = e.lensY;
                points.viewDepth[p] = e.viewDepth, points.weight[p] = g.weight;
            }
        });
        return true;
    }

    bool DrawViewPoints(const ScenePoints& views, const Lighting* lighting, uint64_t frameKey, std::size_t count,
                        ScenePoints& points, Stats* stats) override {
        std::lock_guard<std::mutex> guard(mutex_);
        // PrimaryPoints' views, still recorded: their shading and the draw join them.
        const bool joined = pending_.active && pending_.dense && views.empty() && views.deviceCopy == surfaceCopy_;
        if (!joined) SubmitPending(stats);
        const std::size_t pixels = PointCount(views);
        const bool shadeHere = !views.shaded && lighting != nullptr;
        // The views must be PrimaryPoints' (dense, on the device only) and shaded there or here.
        if (!views.empty() || views.deviceCopy == 0 || views.deviceCopy != surfaceCopy_ || !(views.shaded || shadeHere))
            return false;
        if (pixels >= (std::size_t(1) << 32) || count >= (std::size_t(1) << 32))
            ThrowInput("render.rays = \"gpu\": {} view pixels and {} samples are too many to draw at once", pixels,
                       count);
        points.resize(0);
        points.shaded = true;
        points.deviceCopy = 0;
        if (pixels == 0 || count == 0) return true;
        if (shadeHere) {
            CheckShadeCount(pixels);
            SetUpShade(*lighting, views, pixels, stats);
            QueueShadeResults(pixels, false);  // the shadow rays' count only
        }
        const std::size_t blocks = (pixels + HOLO_VIEW_CDF_BLOCK - 1) / HOLO_VIEW_CDF_BLOCK;
        GrowViewDraw(pixels, blocks, count);
        const GpuViewDrawFrame frame{frameKey, uint32_t(pixels), uint32_t(count), uint32_t(blocks), 0u};
        std::memcpy(viewDrawFrame_.mapped, &frame, sizeof(frame));
        Write(viewDrawSet_, {&viewDrawFrame_, &shadePoints_, &shadeResults_, &viewCdf_, &viewStarts_, &drawnPoints_,
                             &drawnResults_, &drawnCount_},
              false);
        // The views' shading, the four passes, then (where the shading's buffers hold the drawn
        // points already) the drawn points into them for the projection; the total to the host.
        // Where they fit, the commands stay recorded for ShadeAndProject, which joins them
        // (pending_.drawn: one submission a frame, the total read after it); else they are
        // submitted here. Timestamps: the surface pass's end kScatterDone (written here where it
        // did not join), the shading's kShadeDone, the draw's kDrawDone.
        const bool fits = shadeCapacity_ >= count;
        if (joined)
            RecordPendingCount(false);
        else
            Begin();
        VkCommandBuffer commands = slot_.commands;
        const auto compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
        const auto rays = VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR;
        if (slot_.queries && fits && !joined)
            vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, slot_.queries, kScatterDone);
        if (shadeHere) {
            RecordShade(pixels);
            RecordBarrier(commands, rays, compute);
        }
        if (slot_.queries && (shadeHere || fits))
            vkCmdWriteTimestamp(commands, shadeHere ? rays : compute, slot_.queries, kShadeDone);
        for (uint32_t pass = 0; pass < 4; ++pass) {
            const std::size_t items = pass == 0 ? blocks : pass == 1 ? 1 : pass == 2 ? pixels : count;
            const std::size_t groups = (items + 63) / 64;
            const uint32_t x = uint32_t(std::min<std::size_t>(groups, kMaxGroupsX));
            if (pass > 0) RecordBarrier(commands, compute, compute);
            RecordDispatch(commands, context_.ViewDrawKernel(), viewDrawSet_, &pass, sizeof(pass), x,
                           uint32_t((groups + x - 1) / x));
        }
        copies_.push_back({viewStarts_.buffer, viewTotal_.buffer, VkDeviceSize(sizeof(double)),
                           VkDeviceSize(blocks * sizeof(double))});
        if (fits) {
            // The drawn points over the views they were drawn from, before the projection reads them.
            RecordBarrier(commands, compute, VK_PIPELINE_STAGE_TRANSFER_BIT);
            RecordCopies(commands, DrawnIntoShading(count));
            RecordBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, compute | rays);
            if (slot_.queries) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, slot_.queries, kDrawDone);
            pending_ = PendingSurface{true, 0, false, true, shadeHere};
            surfaceCopy_ = points.deviceCopy = NewDeviceCopy();
            surfaceCount_ = count;
            return true;
        }
        Finish(compute, "gpu_scatter", nullptr);
        if (slot_.queries && stats) {
            const uint32_t drawStart = shadeHere ? kShadeDone : joined ? kScatterDone : 0;
            stats->AddTime("gpu_scatter", context_.TimestampMs(slot_, drawStart, 1));
            AddJoinedTimes(*stats, joined, shadeHere);
        }
        if (joined) ResolvePending();
        if (shadeHere && stats) stats->Count("shadow_rays", int64_t(SumWords(rayCountsHost_, HOLO_COUNT_WORDS)));
        // The shading's buffers grow (the views in them are drawn from already), then take the
        // drawn points.
        GrowShade(count, 0);
        Begin();
        RecordBarrier(slot_.commands, compute, VK_PIPELINE_STAGE_TRANSFER_BIT);
        for (const Copy& c : DrawnIntoShading(count)) copies_.push_back(c);
        Finish(compute, "gpu_scatter", stats);
        if (!(ViewTotal() > 0.0)) return true;  // no light in any view: no point, as on the host
        surfaceCopy_ = points.deviceCopy = NewDeviceCopy();
        surfaceCount_ = count;
        return true;
    }

  private:
    // A buffer copy recorded by a submission (copies_, uploads_).
    struct Copy {
        VkBuffer from, to;
        VkDeviceSize bytes;
        VkDeviceSize fromOffset = 0;
    };

    // PrimaryPoints' commands recorded in slot_ and not yet submitted (for ShadeAndProject to
    // join), and their surface pass's workgroups (the hits' count after their offsets); or
    // DrawViewPoints' (drawn), with the views' shading where it ran (drawnShaded).
    struct PendingSurface {
        bool active = false;
        std::size_t groups = 0;
        bool dense = false;  // viewports:K's views: every ray a point, their count the host's
        bool drawn = false;  // viewports:K's points drawn: their count the host's, none without light
        bool drawnShaded = false;
    };
    // What ShadeAndProject's submission leaves for CollectProjection to read after it.
    struct ProjectionTail {
        bool joined = false, shadeHere = false, deviceOnly = false, hostPoints = false, occlusion = false;
        PendingSurface pending;  // the rays it joined
        std::size_t n = 0;       // the points, or where it joined the rays their bound (the samples)
        uint32_t launchWidth = 0;
        std::chrono::steady_clock::time_point start;
        std::vector<uint16_t>* masks = nullptr;  // the host's masks, where they come back
    };
    // ShadeAndProject's submission not yet waited for (`later`), and its frame.
    struct DeferredProjection {
        bool active = false;
        ProjectionTail tail;
        FramePoints* frame = nullptr;
    };
    // Its results once read, until FinishProjection takes them.
    struct DeferredResults {
        bool ready = false;
        const FramePoints* frame = nullptr;
        ShadeStats shading;
        OcclusionStats occlusion;
        Stats stats;
    };

    // After ShadeAndProject's submission (waited for): its device times to `stats`, the hits'
    // count, the shading's and the occlusion rays' counts (into `occlusionStats` where they
    // were cast), the projection's flags, and the points published, on the device or, where
    // asked or where they fail a check or have no light, on the host. `deferred`: the
    // submission's device copy was named when it was made.
    ShadeStats CollectProjection(const ProjectionTail& t, FramePoints& frame, Stats* stats,
                                 OcclusionStats* occlusionStats, bool deferred) {
        const bool joined = t.joined, shadeHere = t.shadeHere, hostPoints = t.hostPoints;
        const PendingSurface& pending = t.pending;
        std::size_t n = t.n;
        ShadeStats shading;
        ScenePoints& points = frame.scene;
        std::vector<uint16_t>* masks = t.masks;
        const uint32_t projectEnd = t.occlusion ? kProjectDone : 1;
        const bool drawn = joined && pending.drawn;
        if (slot_.queries && stats) {
            const uint32_t projectStart = drawn ? kDrawDone : shadeHere ? kShadeDone : 0;
            stats->AddTime("gpu_project", context_.TimestampMs(slot_, projectStart, projectEnd));
            if (t.occlusion) stats->AddTime("gpu_occlusion", context_.TimestampMs(slot_, kProjectDone, 1));
            AddJoinedTimes(*stats, joined, shadeHere || pending.drawnShaded);
            if (drawn) stats->AddTime("gpu_scatter", context_.TimestampMs(slot_, kShadeDone, kDrawDone));
        }
        if (joined) n = ResolvePending();  // the hits' count: the points the rest reads
        if (shadeHere) shading = CollectShade(points, n, !t.deviceOnly);
        if (drawn && pending.drawnShaded) shading.shadowRays += SumWords(rayCountsHost_, HOLO_COUNT_WORDS);
        // Drawn without light in any view: no point, as on the host (the projection, the
        // occlusion rays and a splat recorded meanwhile read the draw's count, 0).
        if (drawn && n == 0) {
            if (deferred) {
                Unpublish();
                frame.deviceCopy = 0;
                frame.deviceOnly = 0;
            }
            return shading;
        }
        // The workgroups' flags (project.comp).
        const auto* groupFlags = static_cast<const uint32_t*>(projectFlags_.mapped);
        const std::size_t groups = ProjectGroups(t.launchWidth, n);
        uint32_t flags = 0;
        for (std::size_t w = 0; w < groups; ++w) flags |= groupFlags[w];
        if (!deferred) deviceCopy_ = frame.deviceCopy = NewDeviceCopy();
        HOLO_CHECK(frame.deviceCopy == deviceCopy_);
        deviceCopyCount_ = n;
        frame.deviceOnly = 0;
        if (t.occlusion) {
            masksCopy_ = deviceCopy_;
            const OcclusionStats occlusion = CollectOcclusion(n, hostPoints ? masks : nullptr);
            if (occlusionStats) *occlusionStats = occlusion;
        }
        // Points that fail the splat's checks, or a frame without light, come back all the
        // same (with their masks): the host's checks and warnings then speak as they do for the
        // host's points.
        if (hostPoints || (flags & HOLO_PROJECT_INVALID) || !(flags & HOLO_PROJECT_LIT)) {
            if (hostPoints) {
                UnpackProjected(frame, n);
                if (stats) stats->Count("hologram_points_read_back", int64_t(n));
            } else {
                DownloadLocked(frame, masks, stats);
            }
        } else {
            frame.deviceOnly = n;
        }
        Publish(t.occlusion);
        if (stats)
            stats->AddTime(
                "project",
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t.start).count());
        return shading;
    }

    // ShadeAndProject's submission left unwaited (`later`) waited for and its results read
    // (CollectProjection) for FinishProjection; every other call does this first.
    void CompleteDeferred() {
        if (!deferred_.active) return;
        const DeferredProjection d = std::exchange(deferred_, DeferredProjection{});
        WaitSubmitted();
        deferredResults_ = DeferredResults{};
        deferredResults_.shading =
            CollectProjection(d.tail, *d.frame, &deferredResults_.stats,
                              d.tail.occlusion ? &deferredResults_.occlusion : nullptr, true);
        deferredResults_.frame = d.frame;
        deferredResults_.ready = true;
    }

    // PrimaryPoints' commands left recorded for ShadeAndProject (pending_) submitted now, for
    // a call that does not join them: their device time added to `stats` as gpu_scatter.
    // viewports:K's drawn points: the views' shadow rays to `stats` as shadow_rays.
    void SubmitPending(Stats* stats) {
        CompleteDeferred();
        if (!pending_.active) return;
        const bool shaded = pending_.drawnShaded;
        Finish(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, "gpu_scatter", stats);
        ResolvePending();
        if (shaded && stats) stats->Count("shadow_rays", int64_t(SumWords(rayCountsHost_, HOLO_COUNT_WORDS)));
    }

    // After the submission of pending_'s commands: the hits' count (the scan's total after the
    // last workgroup's offset), now the surface points' count; viewports:K's drawn points: all
    // of them, or none where no view pixel has light (as on the host).
    std::size_t ResolvePending() {
        const std::size_t n =
            pending_.drawn   ? (ViewTotal() > 0.0 ? surfaceCount_ : 0)
            : pending_.dense ? surfaceCount_
                             : static_cast<const uint32_t*>(groupOffsets_.mapped)[pending_.groups];
        HOLO_CHECK(n <= surfaceCount_);
        surfaceCount_ = n;
        pending_ = PendingSurface{};
        return n;
    }

    // The device times of a submission that joined pending_'s commands (their surface pass
    // ends at kScatterDone: gpu_scatter) and, with `shaded`, shaded after them (to kShadeDone:
    // gpu_shade).
    void AddJoinedTimes(Stats& stats, bool joined, bool shaded) const {
        if (joined) stats.AddTime("gpu_scatter", context_.TimestampMs(slot_, 0, kScatterDone));
        if (shaded) stats.AddTime("gpu_shade", context_.TimestampMs(slot_, joined ? kScatterDone : 0, kShadeDone));
    }

    // Joining pending_'s commands, after the surface pass: the hits' count copied into the
    // shading's and the projection's constants, where the host wrote their bound (with
    // `occlusion`, into the occlusion rays' too); viewports:K's drawn points' count (the
    // samples, or 0 without light) into the projection's and the occlusion rays'; dense views'
    // count is the host's already.
    void RecordPendingCount(bool occlusion) {
        HOLO_CHECK(uploads_.empty());
        VkCommandBuffer commands = slot_.commands;
        const auto rays = VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, compute = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
        if (pending_.dense) {
            RecordBarrier(commands, compute, rays | compute);
            return;
        }
        RecordBarrier(commands, compute | VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT | rays);
        const PendingCount count = PendingCountAt();
        const VkBufferCopy toShade{count.offset, offsetof(GpuShadeFrame, count), sizeof(uint32_t)};
        const VkBufferCopy toProject{count.offset, offsetof(GpuProjectFrame, count), sizeof(uint32_t)};
        if (!pending_.drawn) vkCmdCopyBuffer(commands, count.buffer, shadeFrame_.buffer, 1, &toShade);
        vkCmdCopyBuffer(commands, count.buffer, projectFrame_.buffer, 1, &toProject);
        const VkBufferCopy toOcclusion{count.offset, offsetof(GpuOcclusionFrame, count), sizeof(uint32_t)};
        if (occlusion) vkCmdCopyBuffer(commands, count.buffer, frame_.buffer, 1, &toOcclusion);
        RecordBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, rays | compute);
    }

    // Where pending_'s points' count lies on the device (a uint32): the surface scan's total,
    // or viewdraw.comp's count of the drawn points.
    struct PendingCount {
        VkBuffer buffer = VK_NULL_HANDLE;
        VkDeviceSize offset = 0;
    };
    PendingCount PendingCountAt() const {
        if (pending_.drawn) return {drawnCount_.buffer, 0};
        return {groupOffsets_.buffer, VkDeviceSize(pending_.groups * sizeof(uint32_t))};
    }

    // The copies of the drawn points and radiances into the shading's buffers.
    std::vector<Copy> DrawnIntoShading(std::size_t count) const {
        return {{drawnPoints_.buffer, shadePoints_.buffer, VkDeviceSize(count * sizeof(GpuShadePoint))},
                {drawnResults_.buffer, shadeResults_.buffer, VkDeviceSize(count * sizeof(GpuShadeResult))}};
    }

    // The sum of every view pixel's luminance that viewdraw.comp drew by (read after its submission).
    double ViewTotal() const {
        double total = 0.0;
        std::memcpy(&total, viewTotal_.mapped, sizeof(total));
        return total;
    }

    // viewports:K's draw's buffers, made on first use and grown like the others.
    void GrowViewDraw(std::size_t pixels, std::size_t blocks, std::size_t count) {
        if (!viewDrawSet_) {
            viewDrawFrame_ = context_.CreateBuffer(sizeof(GpuViewDrawFrame), kStorage, MemoryUse::Upload);
            viewTotal_ = context_.CreateBuffer(sizeof(double), kStorage, MemoryUse::Readback);
            drawnCount_ = context_.CreateBuffer(sizeof(uint32_t), kStorage, MemoryUse::Device);
            viewDrawSet_ = AllocateSet(context_.ViewDrawKernel());
        }
        auto grow = [&](VulkanBuffer& buffer, std::size_t bytes) {
            if (buffer.buffer && buffer.size >= bytes) return;
            context_.DestroyBuffer(buffer);
            buffer = context_.CreateBuffer(Doubled(buffer.size, bytes), kStorage, MemoryUse::Device);
        };
        grow(viewCdf_, pixels * sizeof(double));
        grow(viewStarts_, (blocks + 1) * sizeof(double));
        grow(drawnPoints_, count * sizeof(GpuShadePoint));
        grow(drawnResults_, count * sizeof(GpuShadeResult));
    }

    // How many points `points` stands for: its size, or for the device's copy only
    // (PrimaryPoints without hostPoints: empty on the host) the count the device made.
    std::size_t PointCount(const ScenePoints& points) const {
        return points.empty() && points.deviceCopy != 0 && points.deviceCopy == surfaceCopy_ ? surfaceCount_
                                                                                              : points.size();
    }

    // The projection's points of frame.deviceCopy (and the masks of them, where `masks` is
    // given) copied to the host in one submission and unpacked (DownloadFrame).
    void DownloadLocked(FramePoints& frame, std::vector<uint16_t>* masks, Stats* stats) {
        const std::size_t n = deviceCopyCount_;
        HOLO_CHECK(frame.deviceCopy != 0 && frame.deviceCopy == deviceCopy_);
        HOLO_CHECK(!masks || masksCopy_ == deviceCopy_);
        if (n) {
            Begin();
            // The projection's and the occlusion rays' writes, earlier submissions, to the copies.
            RecordBarrier(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR,
                          VK_PIPELINE_STAGE_TRANSFER_BIT);
            copies_.push_back({projected_.buffer, projectedHost_.buffer, VkDeviceSize(n * sizeof(GpuProjectedPoint))});
            if (masks) copies_.push_back({masks_.buffer, masksHost_.buffer, VkDeviceSize(n * sizeof(uint32_t))});
            Finish(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, "gpu_download", stats);
        }
        UnpackProjected(frame, n);
        if (masks) UnpackMasks(n, *masks);
        frame.deviceOnly = 0;
        if (stats) stats->Count("hologram_points_read_back", int64_t(n));
    }

    // projectedHost_'s first n points into frame.hologram and frame.diskRadius.
    void UnpackProjected(FramePoints& frame, std::size_t n) {
        frame.hologram.resize(n);
        frame.diskRadius.resize(n);
        const auto* results = static_cast<const GpuProjectedPoint*>(projectedHost_.mapped);
        HologramPoints& out = frame.hologram;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) {
                const GpuProjectedPoint& r = results[p];
                out.x[p] = r.x, out.y[p] = r.y, out.depth[p] = r.depth;
                out.amplitude[p] = r.amplitude, out.phase[p] = r.phase;
                out.channel[p] = uint8_t(r.channel);
                frame.diskRadius[p] = r.diskRadius;
            }
        });
    }

    // masksHost_'s first n words into `masks`.
    void UnpackMasks(std::size_t n, std::vector<uint16_t>& masks) const {
        masks.resize(n);
        const auto* words = static_cast<const uint32_t*>(masksHost_.mapped);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 65536), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) masks[p] = uint16_t(words[p]);
        });
    }

    // The primary rays' checks, buffers and constants for `count` rays; returns the launch's
    // row width.
    uint32_t SetUpPrimary(const Camera& camera, const PrimaryRays& rays, std::size_t count) {
        if (count >= (std::size_t(1) << 32))
            ThrowInput("render.rays = \"gpu\": {} primary rays are too many at once", count);
        const std::size_t views = rays.viewLenses.size() / 2;
        HOLO_CHECK(views <= kMaxPrimaryViews && 2 * kMaxPrimaryViews <= std::size_t(HOLO_FOVEA_TABLE + 1));
        HOLO_CHECK(!rays.pixelGrid ||
                   std::size_t(rays.width) * std::size_t(rays.height) * std::max<std::size_t>(views, 1) == count);
        GrowPrimary(count);
        GpuPrimaryFrame frame{};
        const Vec3 position = camera.position, right = camera.right, up = camera.up, forward = camera.forward;
        for (int k = 0; k < 3; ++k) {
            frame.cameraPosition[k] = position[k];
            frame.cameraRight[k] = right[k];
            frame.cameraUp[k] = up[k];
            frame.cameraForward[k] = forward[k];
        }
        frame.tanHalfFovX = camera.TanHalfFovX();
        frame.tanHalfFovY = camera.tanHalfFovY;
        frame.lensRadius = camera.lensRadius;
        frame.lensX = rays.lensX;
        frame.lensY = rays.lensY;
        frame.frameKey = rays.frameKey;
        frame.sampling = rays.sampling;
        frame.count = uint32_t(count);
        frame.launchWidth = uint32_t(std::min<std::size_t>(count, kLaunchWidth));
        frame.pixelGrid = rays.pixelGrid ? 1u : 0u;
        frame.width = rays.width;
        frame.height = rays.height;
        frame.views = rays.pixelGrid ? uint32_t(views) : 0u;
        std::memcpy(primaryFrame_.mapped, &frame, sizeof(frame));
        if (rays.pixelGrid && views) std::memcpy(foveaCdf_.mapped, rays.viewLenses.data(), rays.viewLenses.size_bytes());
        if (!rays.pixelGrid && rays.sampling.mode == HOLO_SAMPLING_FOVEATED) {
            HOLO_CHECK(rays.foveaCdf.size() == std::size_t(HOLO_FOVEA_TABLE + 1));
            std::memcpy(foveaCdf_.mapped, rays.foveaCdf.data(), rays.foveaCdf.size_bytes());
        }
        return frame.launchWidth;
    }

  public:

    void UpdateScene(const Scene& scene) override {
        std::lock_guard<std::mutex> guard(mutex_);
        SubmitPending(nullptr);
        accel_.Update(scene);
        UploadMesh(scene);
        BindSet();
        if (shadeSet_) BindShadeSet();
        if (intersectSet_) Write(intersectSet_, {&intersectFrame_, &hostRays_, &hits_});
        if (primarySet_) BindPrimarySet();
    }

    std::string DeviceName() const override { return context_.DeviceName(); }

    uint64_t Submissions() const override { return submissions_.load(); }

    std::string OcclusionPath() const override {
        if (queryKernel_) return "ray queries";
        if (WantsRayQueries() && !context_.HasRayQuery())
            return fmt::format("ray-tracing pipeline ({})", context_.RayQueryProblem());
        return "ray-tracing pipeline";
    }

  private:
    // The projection's points (and, with masks, the occlusion rays' of them) published for
    // the splat's preparation (VulkanContext::PublishFramePoints), or none: before any buffer
    // they name is freed or overwritten, which waits for a preparation reading them.
    // `countBuffer`: where the device holds their count (a uint32 at countOffset), deviceCopyCount_
    // being its bound, until the submission that writes it is waited for.
    void Publish(bool withMasks, VkBuffer countBuffer = VK_NULL_HANDLE, VkDeviceSize countOffset = 0) {
        context_.PublishFramePoints(DeviceFramePoints{deviceCopy_, deviceCopyCount_, projected_.buffer,
                                                      withMasks ? masks_.buffer : VK_NULL_HANDLE, countBuffer,
                                                      countOffset});
    }
    void Unpublish() {
        deviceCopy_ = 0;
        context_.PublishFramePoints(DeviceFramePoints{});
    }

    static void CheckOcclusionCount(std::size_t n) {
        if (n >= (std::size_t(1) << 32) / kDiskSegments)
            ThrowInput("render.rays = \"gpu\": {} points are more than the GPU's occlusion rays take", n);
    }

    // The points' positions, culling normals (OcclusionNormal) and channels into the
    // occlusion rays' buffer.
    void PackOcclusionPoints(const ScenePoints& points, const uint8_t* channels, Stats* stats) {
        const std::size_t n = points.size();
        CheckOcclusionCount(n);
        Grow(n);
        Unpublish();  // the buffer holds these points now, not the projection's
        auto* packed = static_cast<GpuOcclusionPoint*>(points_.mapped);
        const bool geometric = points.geometricNormal[0].size() == n;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) {
                GpuOcclusionPoint& g = packed[p];
                for (int k = 0; k < 3; ++k) g.position[k] = points.position[k][p];
                OcclusionNormal(points, p, geometric, g.normal[0], g.normal[1], g.normal[2]);
                g.channel = channels ? std::min<uint32_t>(channels[p], kChannels - 1) : 0u;
                g.padding = 0;
            }
        });
        if (stats) stats->Count("occlusion_points_uploaded", int64_t(n));
    }

    // The occlusion rays of the n points in points_ (one invocation each, through the ray-query
    // kernel occlude.comp where it is chosen, else occlusion.rgen); the masks read back into `masks` with
    // readMasks (else left empty, on the device only). The culled segments are counted on the
    // device (occlusion_mask.glsl StoreMask).
    OcclusionStats CastOcclusion(const Camera& camera, std::size_t n, const OcclusionSettings& settings,
                                 std::vector<uint16_t>& masks, Stats* stats, bool readMasks = true) {
        masks.clear();
        if (n == 0) return {};
        SetUpOcclusion(camera, n, settings);
        QueueOcclusionResults(n, readMasks);
        Begin();
        RecordOcclusion(n, 0);
        Finish(OcclusionStage(), "gpu_occlusion", stats);
        return CollectOcclusion(n, readMasks ? &masks : nullptr);
    }

    // The occlusion rays' constants for `n` points (a bound, where their count comes from the
    // device: RecordPendingCount).
    void SetUpOcclusion(const Camera& camera, std::size_t n, const OcclusionSettings& settings) {
        CheckOcclusionCount(n);
        GpuOcclusionFrame frame{};
        const Vec3 position = camera.position, right = camera.right, up = camera.up;
        const std::array<double, 3> cone = OcclusionCones(camera, settings);
        for (int k = 0; k < 3; ++k) {
            frame.cameraPosition[k] = position[k];
            frame.cameraRight[k] = right[k];
            frame.cameraUp[k] = up[k];
            frame.coneRadius[k] = cone[k];
        }
        frame.frameKey = RandomFrameKey(settings.seed, settings.frame);
        frame.purpose = uint64_t(RandomPurpose::Occlusion);
        frame.bias = settings.bias;
        frame.count = uint32_t(n);
        frame.launchWidth = uint32_t(std::min<std::size_t>(n, kLaunchWidth));
        std::memcpy(frame_.mapped, &frame, sizeof(frame));
    }

    // The stage the occlusion rays run in: the ray queries' compute kernel or the pipeline's.
    VkPipelineStageFlags OcclusionStage() const {
        return queryKernel_ ? VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT : VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR;
    }

    // The occlusion rays' results for the next Finish to copy out: the culled segments' words,
    // and with readMasks the masks of the `n` points.
    void QueueOcclusionResults(std::size_t n, bool readMasks) {
        if (readMasks) copies_.push_back({masks_.buffer, masksHost_.buffer, VkDeviceSize(n * sizeof(uint32_t))});
        copies_.push_back({culled_.buffer, culledHost_.buffer, VkDeviceSize(HOLO_CULLED_WORDS * sizeof(uint32_t))});
    }

    // Records the occlusion rays of `n` points (SetUpOcclusion's) after the writes of the
    // stages `after` (the projection's, where they join it): the culled words cleared, the
    // rays cast (one invocation a point, through the ray-query kernel occlude.comp where it is
    // chosen, else occlusion.rgen).
    void RecordOcclusion(std::size_t n, VkPipelineStageFlags after) {
        VkCommandBuffer commands = slot_.commands;
        const uint32_t width = uint32_t(std::min<std::size_t>(n, kLaunchWidth));
        vkCmdFillBuffer(commands, culled_.buffer, 0, VK_WHOLE_SIZE, 0u);
        RecordBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT | after, OcclusionStage());
        if (queryKernel_)
            RecordDispatch(commands, *queryKernel_, querySet_, nullptr, 0, (width + 63) / 64,
                           uint32_t((n + width - 1) / width));
        else
            RecordTrace(kernel_, set_, width, n);
    }

    // What QueueOcclusionResults copied out for `n` points: the masks into `masks` where given,
    // the rays and the culled segments (counted on the device, occlusion_mask.glsl StoreMask).
    OcclusionStats CollectOcclusion(std::size_t n, std::vector<uint16_t>* masks) const {
        if (masks) UnpackMasks(n, *masks);
        OcclusionStats occlusion;
        occlusion.rays = uint64_t(n) * kDiskSegments;
        occlusion.segmentsCulled = SumWords(culledHost_, HOLO_CULLED_WORDS);
        return occlusion;
    }

    // The sum of a host-visible buffer's first `count` 32-bit words (the counters the shaders
    // spread their additions over).
    static uint64_t SumWords(const VulkanBuffer& buffer, std::size_t count) {
        const auto* words = static_cast<const uint32_t*>(buffer.mapped);
        uint64_t sum = 0;
        for (std::size_t w = 0; w < count; ++w) sum += words[w];
        return sum;
    }

    static void CheckShadeCount(std::size_t n) {
        if (n >= (std::size_t(1) << 32))
            ThrowInput("render.rays = \"gpu\": {} points are too many to shade", n);
    }

    // The points' positions, normals, albedos, weights and geometric normals (zero where they
    // have none, as OcclusionNormal reads them) into the shading's buffer.
    void PackShadePoints(const ScenePoints& points, Stats* stats) {
        surfaceCopy_ = 0;  // the buffer holds these points now, not PrimaryPoints'
        if (stats) stats->Count("shade_points_uploaded", int64_t(points.size()));
        auto* packed = static_cast<GpuShadePoint*>(shadePoints_.mapped);
        const bool geometric = points.geometricNormal[0].size() == points.size();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 4096), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) {
                GpuShadePoint& g = packed[p];
                for (int k = 0; k < 3; ++k) {
                    g.position[k] = points.position[k][p];
                    g.normal[k] = points.normal[k][p];
                    g.albedo[k] = points.albedo[k][p];
                }
                g.weight = points.weight[p];
                for (int k = 0; k < 3; ++k)
                    g.geometricNormal[k] = geometric ? points.geometricNormal[k][p] : 0.0f;
                g.padding = 0;
            }
        });
    }

    // Shade under the caller's lock; the points stay in the shading's buffers for the
    // projection. Points on the device only: nothing comes back but the shadow rays' count.
    ShadeStats ShadeLocked(const Lighting& lighting, ScenePoints& points, Stats* stats) {
        const std::size_t n = PointCount(points);
        CheckShadeCount(n);
        points.shaded = true;
        if (n == 0) return {};
        SetUpShade(lighting, points, n, stats);
        const bool host = points.size() == n;
        QueueShadeResults(n, host);
        Begin();
        RecordShade(n);
        Finish(VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, "gpu_shade", stats);
        return CollectShade(points, n, host);
    }

    // The shading's results for the next Finish to copy out: the radiances (and each point's
    // shadow rays) where the host has the points, else only the shadow rays' count
    // (shade.rgen's words).
    void QueueShadeResults(std::size_t n, bool host) {
        if (host)
            copies_.push_back({shadeResults_.buffer, shadeResultsHost_.buffer, VkDeviceSize(n * sizeof(GpuShadeResult))});
        else
            copies_.push_back({rayCounts_.buffer, rayCountsHost_.buffer, VkDeviceSize(HOLO_COUNT_WORDS * sizeof(uint32_t))});
    }

    // The shading's points (read where PrimaryPoints left them, else packed), lights and
    // constants for `n` points.
    void SetUpShade(const Lighting& lighting, const ScenePoints& points, std::size_t n, Stats* stats) {
        // Points PrimaryPoints made are in the shading's buffer already (and maybe only there).
        const bool onDevice = points.deviceCopy != 0 && points.deviceCopy == surfaceCopy_ && n == surfaceCount_;
        GrowShade(n, lighting.lights.size());
        if (!onDevice) PackShadePoints(points, stats);
        auto* lights = static_cast<GpuLight*>(lights_.mapped);
        for (std::size_t l = 0; l < lighting.lights.size(); ++l) {
            const Light& light = lighting.lights[l];
            const bool point = light.type == Light::Type::Point;
            const Vec3 where = point ? light.position : light.direction;
            for (int k = 0; k < 3; ++k) {
                lights[l].where[k] = float(where[k]);
                lights[l].intensity[k] = light.intensity[k];
            }
            lights[l].type = point ? HOLO_LIGHT_POINT : HOLO_LIGHT_DIRECTIONAL;
            lights[l].padding = 0;
        }
        GpuShadeFrame frame{};
        for (int k = 0; k < 3; ++k) frame.ambient[k] = lighting.ambient[k];
        frame.bias = lighting.shadowBias;
        frame.count = uint32_t(n);
        frame.lights = uint32_t(lighting.lights.size());
        frame.launchWidth = uint32_t(std::min<std::size_t>(n, kLaunchWidth));
        std::memcpy(shadeFrame_.mapped, &frame, sizeof(frame));
    }

    // Records the shading of `n` points (SetUpShade's): the counts cleared, the rays traced.
    void RecordShade(std::size_t n) {
        vkCmdFillBuffer(slot_.commands, rayCounts_.buffer, 0, VK_WHOLE_SIZE, 0u);
        RecordBarrier(slot_.commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR);
        RecordTrace(*shadeKernel_, shadeSet_, uint32_t(std::min<std::size_t>(n, kLaunchWidth)), n);
    }

    // What QueueShadeResults copied out: with `host` the radiances of the host's `n` points and
    // their shadow rays, else the shadow rays' count.
    ShadeStats CollectShade(ScenePoints& points, std::size_t n, bool host) const {
        if (!host) return {SumWords(rayCountsHost_, HOLO_COUNT_WORDS)};
        const auto* results = static_cast<const GpuShadeResult*>(shadeResultsHost_.mapped);
        uint64_t rays = 0;
        for (std::size_t p = 0; p < n; ++p) {
            for (int k = 0; k < 3; ++k) points.radiance[k][p] = results[p].radiance[k];
            rays += results[p].rays;
        }
        return {rays};
    }

    // Where the occlusion rays run: ray queries from a compute kernel (occlude.comp) with
    // HOLO_VULKAN_RAY_QUERY=1 where the device has them, else the ray-tracing pipeline
    // (occlusion.rgen), the path every ray-tracing device runs (docs/gpu.md "Rays").
    static bool WantsRayQueries() { return VulkanSwitchOn("HOLO_VULKAN_RAY_QUERY"); }

    // Whether ShadeAndProject waits for its submission even where the caller could take the
    // rest later: HOLO_VULKAN_RAYS_WAIT = "1" or "0", else on a device that runs on the host's
    // own cores (lavapipe: the splat's recording and the rays share the cores, and measured
    // there the frames came 2-3% slower left running, docs/gpu.md).
    bool RaysWaited() const {
        return EnvironmentChoice("HOLO_VULKAN_RAYS_WAIT", context_.IsCpuDevice(), "wait on a CPU device only");
    }

    static void RecordCopies(VkCommandBuffer commands, const std::vector<Copy>& copies) {
        for (const Copy& c : copies) {
            const VkBufferCopy region{c.fromOffset, 0, c.bytes};
            vkCmdCopyBuffer(commands, c.from, c.to, 1, &region);
        }
    }

    // Begins a dispatch's commands: its first timestamp, then the host-to-device copies it
    // reads (uploads_).
    void Begin() {
        HOLO_CHECK(!pending_.active);  // submitted by SubmitPending, or joined without a Begin
        context_.BeginCommands(slot_);
        VkCommandBuffer commands = slot_.commands;
        if (slot_.queries) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, slot_.queries, 0);
        if (uploads_.empty()) return;
        RecordCopies(commands, uploads_);
        uploads_.clear();
        RecordBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT,
                      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR);
    }

    // Ends a dispatch: its second timestamp, the barrier to the host's reads, the submission
    // and the wait; the device time goes to stats[timer].
    // With copies_ (results that stay in device memory for the device's next stages), those
    // are copied into their host-visible twins before the host reads them.
    void Finish(VkPipelineStageFlags stage, const char* timer, Stats* stats) {
        End(stage);
        WaitSubmitted();
        if (slot_.queries && stats) stats->AddTime(timer, context_.TimestampMs(slot_, 0, 1));
    }

    // Finish's first half: the second timestamp, the copies, the barrier to the host's reads
    // and the submission, not waited for (WaitSubmitted).
    void End(VkPipelineStageFlags stage) {
        VkCommandBuffer commands = slot_.commands;
        if (slot_.queries) vkCmdWriteTimestamp(commands, VkPipelineStageFlagBits(stage), slot_.queries, 1);
        VkPipelineStageFlags last = stage;
        VkAccessFlags written = VK_ACCESS_SHADER_WRITE_BIT;
        if (!copies_.empty()) {
            VkMemoryBarrier toCopy{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            toCopy.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            toCopy.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
            vkCmdPipelineBarrier(commands, stage, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &toCopy, 0, nullptr, 0,
                                 nullptr);
            RecordCopies(commands, copies_);
            copies_.clear();
            last = VK_PIPELINE_STAGE_TRANSFER_BIT;
            written = VK_ACCESS_TRANSFER_WRITE_BIT;
        }
        VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        toHost.srcAccessMask = written;
        toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(commands, last, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0, nullptr, 0, nullptr);
        context_.SubmitCommands(slot_, false);
        ++submissions_;
    }

    void WaitSubmitted() { context_.WaitCommands(slot_); }

    // One dispatch of `kernel` over `count` points in rows of `width`, submitted and waited
    // for; its device time goes to stats[timer].
    void Trace(const RayKernel& kernel, VkDescriptorSet set, uint32_t width, std::size_t count,
               const char* timer, Stats* stats) {
        Begin();
        RecordTrace(kernel, set, width, count);
        Finish(VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, timer, stats);
    }

    // Records the ray-tracing dispatch of `kernel` over `count` rays in rows of `width`.
    void RecordTrace(const RayKernel& kernel, VkDescriptorSet set, uint32_t width, std::size_t count) {
        VkCommandBuffer commands = slot_.commands;
        vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, kernel.pipeline);
        vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, kernel.layout, 0, 1, &set,
                                0, nullptr);
        const uint32_t height = uint32_t((count + width - 1) / width);
        context_.Rt().cmdTraceRays(commands, &kernel.raygen, &kernel.miss, &kernel.hit, &kernel.callable,
                                   width, height, 1);
    }

    // The shading's buffers and descriptor set, made on its first use and grown like the
    // occlusion's.
    void GrowShade(std::size_t count, std::size_t lights) {
        if (!shadeSet_) {
            shadeKernel_ = &context_.ShadeKernel();
            shadeFrame_ = context_.CreateBuffer(sizeof(GpuShadeFrame), kStorage, MemoryUse::Upload);
            shadeSet_ = AllocateSet(*shadeKernel_);
        }
        bool changed = !shadePoints_.buffer;
        if (!lights_.buffer || lights_.size < std::max<std::size_t>(lights, 1) * sizeof(GpuLight)) {
            context_.DestroyBuffer(lights_);
            lights_ = context_.CreateBuffer(std::max<std::size_t>(lights, 4) * sizeof(GpuLight), kStorage,
                                            MemoryUse::Upload);
            changed = true;
        }
        if (!shadePoints_.buffer || shadeCapacity_ < count) {
            const std::size_t capacity = Doubled(shadeCapacity_, count);
            context_.DestroyBuffer(shadePoints_);
            context_.DestroyBuffer(shadeResults_);
            context_.DestroyBuffer(shadeResultsHost_);
            shadePoints_ =
                context_.CreateBuffer(capacity * sizeof(GpuShadePoint), kStorage, MemoryUse::Upload);
            // The radiances stay in device memory for the projection; the host reads its twin.
            shadeResults_ =
                context_.CreateBuffer(capacity * sizeof(GpuShadeResult), kStorage, MemoryUse::Device);
            shadeResultsHost_ =
                context_.CreateBuffer(capacity * sizeof(GpuShadeResult), kStorage, MemoryUse::Readback);
            shadeCapacity_ = capacity;
            surfaceCopy_ = 0;  // the device's surface points went with the old buffer
            changed = true;
        }
        if (changed) BindShadeSet();
    }

    // The projection's buffers and set (its own output; its inputs are the shading's
    // buffers), made on first use and grown like the others. After GrowShade.
    void GrowProject(std::size_t count) {
        if (!projectSet_) {
            projectKernel_ = &context_.ProjectKernel();
            projectFrame_ = context_.CreateBuffer(sizeof(GpuProjectFrame), kStorage, MemoryUse::Upload);
            projectSet_ = AllocateSet(*projectKernel_);
        }
        if (projected_.buffer && projectCapacity_ >= count) return;
        const std::size_t capacity = Doubled(projectCapacity_, count);
        context_.WaitForFramePointsReader();  // a frame in flight may still read them
        context_.DestroyBuffer(projected_);
        context_.DestroyBuffer(projectedHost_);
        // Device memory for the splat's preparation, which reads the points there; the host's
        // copy comes through projectedHost_.
        projectedHost_ = context_.CreateBuffer(capacity * sizeof(GpuProjectedPoint), kStorage, MemoryUse::Readback);
        context_.DestroyBuffer(projectFlags_);
        // One word a workgroup: its flags (project.comp).
        projectFlags_ = context_.CreateBuffer(
            ProjectGroups(uint32_t(std::min<std::size_t>(capacity, kLaunchWidth)), capacity) * sizeof(uint32_t),
            kStorage, MemoryUse::Readback);
        projected_ =
            context_.CreateBuffer(capacity * sizeof(GpuProjectedPoint), kStorage, MemoryUse::Device);
        projectCapacity_ = capacity;
        BindProjectSet();
    }

    // The projection reads the shading's buffers and writes the occlusion rays' points: rebound
    // whenever any of those sets' buffers change.
    void BindProjectSet() {
        if (projectSet_ && projected_.buffer)
            Write(projectSet_, {&projectFrame_, &shadePoints_, &shadeResults_, &projected_, &points_, &projectFlags_},
                  false);
    }

    // The closest hits' buffers and set, likewise.
    void GrowIntersect(std::size_t count) {
        if (!intersectSet_) {
            intersectKernel_ = &context_.IntersectKernel();
            intersectFrame_ = context_.CreateBuffer(sizeof(GpuIntersectFrame), kStorage, MemoryUse::Upload);
            intersectSet_ = AllocateSet(*intersectKernel_);
        }
        if (hostRays_.buffer && intersectCapacity_ >= count) return;
        const std::size_t capacity = Doubled(intersectCapacity_, count);
        context_.DestroyBuffer(hostRays_);
        context_.DestroyBuffer(hits_);
        hostRays_ = context_.CreateBuffer(capacity * sizeof(Ray), kStorage, MemoryUse::Upload);
        hits_ = context_.CreateBuffer(capacity * sizeof(GpuHit), kStorage, MemoryUse::Readback);
        intersectCapacity_ = capacity;
        Write(intersectSet_, {&intersectFrame_, &hostRays_, &hits_});
    }

    // The primary rays' buffers and set, likewise; the foveated CDF table has its fixed size.
    void GrowPrimary(std::size_t count) {
        if (!primarySet_) {
            primaryKernel_ = &context_.PrimaryKernel();
            primaryFrame_ = context_.CreateBuffer(sizeof(GpuPrimaryFrame), kStorage, MemoryUse::Upload);
            foveaCdf_ =
                context_.CreateBuffer((HOLO_FOVEA_TABLE + 1) * sizeof(double), kStorage, MemoryUse::Upload);
            primarySet_ = AllocateSet(*primaryKernel_);
        }
        if (primarySamples_.buffer && primaryCapacity_ >= count) return;
        const std::size_t capacity = Doubled(primaryCapacity_, count);
        context_.DestroyBuffer(primarySamples_);
        context_.DestroyBuffer(primarySamplesHost_);
        // In device memory for the surface pass (PrimaryPoints); PrimaryHits reads the twin.
        primarySamples_ =
            context_.CreateBuffer(capacity * sizeof(GpuPrimarySample), kStorage, MemoryUse::Device);
        primarySamplesHost_ =
            context_.CreateBuffer(capacity * sizeof(GpuPrimarySample), kStorage, MemoryUse::Readback);
        primaryCapacity_ = capacity;
        BindPrimarySet();
    }

    void BindPrimarySet() { Write(primarySet_, {&primaryFrame_, &foveaCdf_, &primarySamples_}); }

    // The surface pass's buffers for `count` samples (PrimaryPoints; the shading's points come
    // from GrowShade) and its two sets, the pass's and the scan's, made on first use and grown
    // like the others.
    void GrowSurface(std::size_t count) {
        if (!surfaceSet_) {
            surfaceKernel_ = &context_.SurfaceKernel();
            surfaceFrame_ = context_.CreateBuffer(sizeof(GpuSurfaceFrame), kStorage, MemoryUse::Upload);
            scanBlocks_ = context_.CreateBuffer((kScanBlock + 1) * sizeof(uint64_t), kStorage, MemoryUse::Device);
            surfaceSet_ = AllocateSet(*surfaceKernel_);
            scanSet_ = AllocateSet(context_.ScanKernel());
        }
        if (surfaceExtras_.buffer && surfaceCapacity_ >= count) return;
        const std::size_t capacity = Doubled(surfaceCapacity_, count);
        const std::size_t groups = (capacity + HOLO_SURFACE_GROUP - 1) / HOLO_SURFACE_GROUP;
        context_.WaitForFramePointsReader();  // a frame in flight may still read the hits' count there
        for (VulkanBuffer* b : {&shadePointsHost_, &surfaceExtras_, &groupCounts_, &groupOffsets_, &groupCursor_})
            context_.DestroyBuffer(*b);
        shadePointsHost_ = context_.CreateBuffer(capacity * sizeof(GpuShadePoint), kStorage, MemoryUse::Readback);
        surfaceExtras_ = context_.CreateBuffer(capacity * sizeof(GpuSurfaceExtra), kStorage, MemoryUse::Readback);
        groupCounts_ = context_.CreateBuffer(groups * sizeof(uint32_t), kStorage, MemoryUse::Device);
        groupOffsets_ = context_.CreateBuffer((groups + 1) * sizeof(uint32_t), kStorage, MemoryUse::Readback);
        groupCursor_ = context_.CreateBuffer(groups * sizeof(uint32_t), kStorage, MemoryUse::Device);
        surfaceCapacity_ = capacity;
    }

    // Both of the surface pass's sets, bound before each use (its inputs grow elsewhere too:
    // the samples, the shading's points, the mesh).
    void BindSurfaceSets() {
        Write(surfaceSet_,
              {&surfaceFrame_, &primarySamples_, &groupCounts_, &groupOffsets_, &shadePoints_, &shadePointsHost_,
               &surfaceExtras_, &meshVertices_, &meshTriangles_, &meshMaterials_, &meshTexels_},
              false);
        Write(scanSet_, {&groupCounts_, &groupOffsets_, &groupCursor_, &scanBlocks_}, false);
    }

    // The scene's vertex attributes, triangles, materials and texture images in the surface
    // pass's layout (GpuSurfaceFrame), and the constants that say where each starts. A mesh
    // that one buffer cannot span leaves the surface points to the host (PrimaryPoints
    // declines).
    void UploadMesh(const Scene& scene) {
        meshOnDevice_ = false;
        surfaceCopy_ = 0;
        for (VulkanBuffer* b : {&meshVertices_, &meshTriangles_, &meshMaterials_, &meshTexels_})
            context_.DestroyBuffer(*b);
        const std::size_t vertices = scene.VertexCount(), triangles = scene.TriangleCount();
        const bool uvs = !scene.uvs.empty(), colors = !scene.colors.empty();
        std::vector<float> floats(scene.positions.begin(), scene.positions.begin() + 3 * vertices);
        floats.insert(floats.end(), scene.normals.begin(), scene.normals.end());
        floats.insert(floats.end(), scene.uvs.begin(), scene.uvs.end());
        floats.insert(floats.end(), scene.colors.begin(), scene.colors.end());
        std::vector<uint32_t> words(scene.indices);
        words.insert(words.end(), scene.triangleMaterial.begin(), scene.triangleMaterial.end());
        std::vector<GpuMaterial> materials;
        std::vector<std::size_t> firstTexel;  // each texture's first byte
        std::size_t texelBytes = 0;
        for (const Texture& texture : scene.textures) {
            firstTexel.push_back(texelBytes);
            texelBytes += texture.srgb.size();
        }
        std::vector<uint32_t> texels((texelBytes + 3) / 4 + 1, 0u);
        for (std::size_t t = 0; t < scene.textures.size(); ++t)
            std::memcpy(reinterpret_cast<uint8_t*>(texels.data()) + firstTexel[t], scene.textures[t].srgb.data(),
                        scene.textures[t].srgb.size());
        for (const Material& m : scene.materials) {
            GpuMaterial g{};
            for (int c = 0; c < 3; ++c) g.baseColor[c] = m.baseColor[c];
            g.texture = -1;
            if (m.texture >= 0 && uvs) {
                const Texture& texture = scene.textures[std::size_t(m.texture)];
                g.texture = m.texture;
                g.first = uint32_t(firstTexel[std::size_t(m.texture)]);
                g.width = texture.width, g.height = texture.height;
            }
            materials.push_back(g);
        }
        const VkDeviceSize range = context_.MaxStorageBufferRange();
        for (std::size_t bytes : {floats.size() * sizeof(float), words.size() * sizeof(uint32_t),
                                  materials.size() * sizeof(GpuMaterial), texels.size() * sizeof(uint32_t)})
            if (bytes > range || bytes >= (std::size_t(1) << 32)) return;
        auto upload = [&](VulkanBuffer& buffer, const void* data, std::size_t bytes) {
            buffer = context_.CreateBuffer(std::max<std::size_t>(bytes, 16), kStorage, MemoryUse::Upload);
            std::memcpy(buffer.mapped, data, bytes);
        };
        upload(meshVertices_, floats.data(), floats.size() * sizeof(float));
        upload(meshTriangles_, words.data(), words.size() * sizeof(uint32_t));
        upload(meshMaterials_, materials.data(), materials.size() * sizeof(GpuMaterial));
        upload(meshTexels_, texels.data(), texels.size() * sizeof(uint32_t));
        GpuSurfaceFrame& c = surfaceConstants_;
        c = GpuSurfaceFrame{};
        const std::array<float, 256>& toLinear = SrgbToLinearTable();
        std::copy(toLinear.begin(), toLinear.end(), c.toLinear);
        c.normalsAt = uint32_t(3 * vertices);
        c.uvsAt = uvs ? uint32_t(6 * vertices) : HOLO_SURFACE_NONE;
        c.colorsAt = colors ? uint32_t((uvs ? 8 : 6) * vertices) : HOLO_SURFACE_NONE;
        c.materialsAt = uint32_t(3 * triangles);
        meshOnDevice_ = true;
    }

    template <class Kernel>
    VkDescriptorSet AllocateSet(const Kernel& kernel) {
        VkDescriptorSetAllocateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        setInfo.descriptorPool = pool_;
        setInfo.descriptorSetCount = 1;
        setInfo.pSetLayouts = &kernel.setLayout;
        VkDescriptorSet set = VK_NULL_HANDLE;
        CheckVulkan(vkAllocateDescriptorSets(context_.Device(), &setInfo, &set), "vkAllocateDescriptorSets");
        return set;
    }

    // The projection's workgroups over `count` points in rows of `width` (Dispatch's grid).
    static std::size_t ProjectGroups(uint32_t width, std::size_t count) {
        return std::size_t((width + 63) / 64) * ((count + width - 1) / width);
    }

    // A capacity of at least `count` items, doubling from `have` (at least 1024).
    static std::size_t Doubled(std::size_t have, std::size_t count) {
        std::size_t capacity = std::max<std::size_t>(have, 1024);
        while (capacity < count) capacity *= 2;
        return capacity;
    }

    void BindShadeSet() {
        Write(shadeSet_, {&shadeFrame_, &lights_, &shadePoints_, &shadeResults_, &rayCounts_});
        BindProjectSet();
    }

    // Binding 0 the top level, then the buffers; without `scene`, the buffers from binding 0.
    void Write(VkDescriptorSet set, std::initializer_list<const VulkanBuffer*> buffers, bool scene = true) {
        VkAccelerationStructureKHR top = accel_.Top();
        VkWriteDescriptorSetAccelerationStructureKHR accelInfo{
            VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET_ACCELERATION_STRUCTURE_KHR};
        accelInfo.accelerationStructureCount = 1;
        accelInfo.pAccelerationStructures = &top;
        std::vector<VkDescriptorBufferInfo> infos;
        for (const VulkanBuffer* b : buffers) infos.push_back({b->buffer, 0, VK_WHOLE_SIZE});
        const std::size_t first = scene ? 1 : 0;  // the first buffer's binding
        std::vector<VkWriteDescriptorSet> writes(infos.size() + first);
        for (std::size_t k = 0; k < writes.size(); ++k) {
            writes[k] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
            writes[k].dstSet = set;
            writes[k].dstBinding = uint32_t(k);
            writes[k].descriptorCount = 1;
            const bool top = scene && k == 0;
            writes[k].descriptorType =
                top ? VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            if (top)
                writes[k].pNext = &accelInfo;
            else
                writes[k].pBufferInfo = &infos[k - first];
        }
        vkUpdateDescriptorSets(context_.Device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
    }

    void Create() {
        VkDevice device = context_.Device();
        frame_ = context_.CreateBuffer(sizeof(GpuOcclusionFrame), kStorage, MemoryUse::Upload);
        culled_ = context_.CreateBuffer(HOLO_CULLED_WORDS * sizeof(uint32_t), kStorage, MemoryUse::Device);
        culledHost_ = context_.CreateBuffer(HOLO_CULLED_WORDS * sizeof(uint32_t), kStorage, MemoryUse::Readback);
        rayCounts_ = context_.CreateBuffer(HOLO_COUNT_WORDS * sizeof(uint32_t), kStorage, MemoryUse::Device);
        rayCountsHost_ = context_.CreateBuffer(HOLO_COUNT_WORDS * sizeof(uint32_t), kStorage, MemoryUse::Readback);
        // Six sets: the occlusion's (the pipeline's and the ray queries'), the shading's, the
        // closest hits', the primary rays' and the projection's (no top level).
        // Two more without it: the surface pass's and its scan's.
        // And viewports:K's draw's.
        const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR, 5},
                                               {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 56}};
        VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        poolInfo.maxSets = 10;
        poolInfo.poolSizeCount = 2;
        poolInfo.pPoolSizes = sizes;
        CheckVulkan(vkCreateDescriptorPool(device, &poolInfo, nullptr, &pool_), "vkCreateDescriptorPool");
        set_ = AllocateSet(kernel_);
        if (WantsRayQueries() && context_.HasRayQuery()) {
            queryKernel_ = &context_.OccludeKernel();
            querySet_ = AllocateSet(*queryKernel_);
        }
        Grow(1024);
        slot_ = context_.CreateCommandSlot(6);  // a submission's start and end, kShadeDone, kScatterDone, kProjectDone, kDrawDone
    }

    void Destroy() {
        VkDevice device = context_.Device();
        if (std::exchange(deferred_.active, false)) WaitSubmitted();
        if (deviceCopy_) Unpublish();
        context_.WaitForFramePointsReader();
        context_.DestroyCommandSlot(slot_);
        if (pool_) vkDestroyDescriptorPool(device, pool_, nullptr);
        for (VulkanBuffer* b : {&frame_, &culled_, &culledHost_, &rayCounts_, &rayCountsHost_, &points_, &masks_, &shadeFrame_, &lights_, &shadePoints_,
                                &shadeResults_, &intersectFrame_, &hostRays_, &hits_, &primaryFrame_,
                                &foveaCdf_, &primarySamples_, &projectFrame_, &projected_, &projectedHost_,
                                &masksHost_, &shadeResultsHost_, &primarySamplesHost_, &projectFlags_, &surfaceFrame_, &scanBlocks_, &shadePointsHost_, &surfaceExtras_,
                                &groupCounts_, &groupOffsets_, &groupCursor_, &meshVertices_, &meshTriangles_,
                                &meshMaterials_, &meshTexels_, &viewDrawFrame_, &viewCdf_, &viewStarts_,
                                &drawnPoints_, &drawnResults_, &viewTotal_, &drawnCount_})
            context_.DestroyBuffer(*b);
        pool_ = VK_NULL_HANDLE;
    }

    // Per-frame buffers grow, doubling, to hold `count` points; steady frames allocate nothing.
    void Grow(std::size_t count) {
        if (points_.buffer && capacity_ >= count) return;
        const std::size_t capacity = Doubled(capacity_, count);
        Unpublish();
        context_.WaitForFramePointsReader();  // a frame in flight may still read the masks
        context_.DestroyBuffer(points_);  // no dispatch in flight: SegmentMasks waited for it
        context_.DestroyBuffer(masks_);
        context_.DestroyBuffer(masksHost_);
        points_ = context_.CreateBuffer(capacity * sizeof(GpuOcclusionPoint), kStorage, MemoryUse::Upload);
        // The masks stay in device memory for the splat's preparation; the host reads masksHost_.
        masks_ = context_.CreateBuffer(capacity * sizeof(uint32_t), kStorage, MemoryUse::Device);
        masksHost_ = context_.CreateBuffer(capacity * sizeof(uint32_t), kStorage, MemoryUse::Readback);
        capacity_ = capacity;
        BindSet();
    }

    void BindSet() {
        Write(set_, {&frame_, &points_, &masks_, &culled_});
        if (querySet_) Write(querySet_, {&frame_, &points_, &masks_, &culled_});
        BindProjectSet();
    }

    // The timestamps of ShadeAndProject's submission (0 and 1: its start and end): after the
    // shading, after the surface pass where PrimaryPoints' commands joined it, and after the
    // projection where the occlusion rays did.
    // viewports:K's draw joined: its end (kDrawDone, after the shading and the draw).
    static constexpr uint32_t kShadeDone = 2, kScatterDone = 3, kProjectDone = 4, kDrawDone = 5;
    PendingSurface pending_;
    DeferredProjection deferred_;
    DeferredResults deferredResults_;
    std::atomic<uint64_t> submissions_{0};  // Finish's and End's submissions

    VulkanContext& context_;
    const RayKernel& kernel_;
    VulkanAccel accel_;
    VulkanBuffer frame_, points_, masks_, masksHost_;
    VulkanBuffer culled_, culledHost_;  // the occlusion rays' culled segments (HOLO_CULLED_WORDS words)
    VulkanBuffer rayCounts_, rayCountsHost_;  // the shading's shadow rays (HOLO_COUNT_WORDS words)
    // Device-to-host copies the next Finish records (device results the host reads too).
    std::vector<Copy> copies_;
    std::vector<Copy> uploads_;  // host-to-device copies the next Begin records
    std::size_t capacity_ = 0;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
    const ComputeKernel* queryKernel_ = nullptr;  // the ray queries' kernel, when they cast the occlusion rays
    VkDescriptorSet querySet_ = VK_NULL_HANDLE;
    std::mutex mutex_;  // one caller at a time: the buffers and the command slot are shared
    CommandSlot slot_;
    const RayKernel* shadeKernel_ = nullptr;
    VulkanBuffer shadeFrame_, lights_, shadePoints_, shadeResults_, shadeResultsHost_;
    std::size_t shadeCapacity_ = 0;
    VkDescriptorSet shadeSet_ = VK_NULL_HANDLE;
    const RayKernel* intersectKernel_ = nullptr;
    VulkanBuffer intersectFrame_, hostRays_, hits_;
    std::size_t intersectCapacity_ = 0;
    VkDescriptorSet intersectSet_ = VK_NULL_HANDLE;
    const RayKernel* primaryKernel_ = nullptr;
    VulkanBuffer primaryFrame_, foveaCdf_, primarySamples_, primarySamplesHost_;
    std::size_t primaryCapacity_ = 0;
    VkDescriptorSet primarySet_ = VK_NULL_HANDLE;
    const ComputeKernel* projectKernel_ = nullptr;
    // projectFlags_: the flags of each workgroup of the projection (project.comp).
    VulkanBuffer projectFrame_, projected_, projectedHost_, projectFlags_;
    std::size_t projectCapacity_ = 0;
    VkDescriptorSet projectSet_ = VK_NULL_HANDLE;
    const ComputeKernel* surfaceKernel_ = nullptr;
    // The surface pass's constants and buffers (PrimaryPoints): the host's copy of the shading's
    // points and the rest of each point, the workgroups' hit counts, their offsets (the scan's,
    // with the total after them) and the scan's cursors and block sums; the mesh.
    VulkanBuffer surfaceFrame_, shadePointsHost_, surfaceExtras_, groupCounts_, groupOffsets_, groupCursor_,
        scanBlocks_;
    VulkanBuffer meshVertices_, meshTriangles_, meshMaterials_, meshTexels_;
    GpuSurfaceFrame surfaceConstants_{};  // the mesh's part, from UploadMesh
    bool meshOnDevice_ = false;
    std::size_t surfaceCapacity_ = 0;
    VkDescriptorSet surfaceSet_ = VK_NULL_HANDLE, scanSet_ = VK_NULL_HANDLE;
    // The points PrimaryPoints left in the shading's buffer (ScenePoints::deviceCopy), 0 for
    // none, and their count.
    uint64_t surfaceCopy_ = 0;
    std::size_t surfaceCount_ = 0;
    // The projection whose points the occlusion buffer holds (FramePoints::deviceCopy), 0 for
    // none, and their count.
    uint64_t deviceCopy_ = 0;
    std::size_t deviceCopyCount_ = 0;
    // The projection whose points' masks the masks' buffer holds (FrameSegmentMasks on the
    // device's points), 0 for none.
    uint64_t masksCopy_ = 0;
    // viewports:K's draw (DrawViewPoints): its constants, the CDF, the blocks' starts (the
    // total after them), the drawn points and radiances, the total's host copy; its set.
    VulkanBuffer viewDrawFrame_, viewCdf_, viewStarts_, drawnPoints_, drawnResults_, viewTotal_;
    VulkanBuffer drawnCount_;  // viewdraw.comp's: the drawn points' count (0 without light)
    VkDescriptorSet viewDrawSet_ = VK_NULL_HANDLE;
};

}  // namespace

std::unique_ptr<DeviceRays> MakeDeviceRays(const Scene& scene, std::string& why) {
    // A bad HOLO_VULKAN_CACHE_BYTES or HOLO_VULKAN_MAX_BUFFER_BYTES would fail the context too, and read here as a reason to
    // trace on the CPU: it is the user's error (one line, exit status 2), so it goes first.
    VulkanCacheBudget();
    VulkanMaxBufferBytes();
    VulkanContext* context = nullptr;
    try {
        context = &VulkanContext::Shared();
    } catch (const InputError& e) {
        why = e.what();
        return nullptr;
    }
    if (!context->HasRayTracing()) {
        why = fmt::format("the Vulkan device has no ray tracing: {}", context->RayTracingProblem());
        return nullptr;
    }
    return std::make_unique<VulkanRays>(*context, scene);
}

}  // namespace holo
