// Scene to points, end to end (DESIGN.md pipeline: scene -> scatter -> shade -> assign ->
// project): what `holo points`, `holo render` and `holo bench` call. Built once per run
// (loading, camera and lights, Embree's acceleration structure, scatterer tables), then
// Frame(f) for each of the n_h frames.
#pragma once

#include <tbb/task_arena.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/project/project.h"
#include "holo/scatter/scatter.h"
#include "holo/scene/load.h"
#include "holo/scene/ray_tracer.h"
#include "holo/scene/scene.h"
#include "holo/shade/shade.h"
#include "holo/splat/occlusion.h"
#include "holo/util/stats.h"

namespace holo {

struct PointStats {
    double scatterMs = 0, shadeMs = 0, projectMs = 0;
    uint64_t samples = 0;     // n_p asked for
    uint64_t points = 0;      // points made (rays that missed give none)
    uint64_t rays = 0;        // primary rays
    uint64_t shadowRays = 0;  // shading rays
    double gpuShadeMs = 0;    // the device's time of the shading (render.rays on the GPU), else 0
    double gpuScatterMs = 0;  // the device's time of the primary rays, likewise
    double gpuProjectMs = 0;  // the device's time of the projection (after the GPU's shading), likewise
    // The occlusion rays where they joined the GPU's projection (Frame's `occlusion`): the
    // device's time, and the host's, the part of the call's interval the device spent on them.
    double gpuOcclusionMs = 0, occlusionMs = 0;
    // Points packed and uploaded for the GPU's shading: 0 where the device made them itself
    // (DeviceRays::PrimaryPoints) or the CPU shaded.
    uint64_t shadePointsUploaded = 0;
    uint64_t pointsReadBack = 0;  // ScatterStats::pointsReadBack
    uint64_t hologramPointsReadBack = 0;  // read back by the projection on the GPU (hologram_points_read_back)
};

class DeviceRays;
struct JoinedOcclusion;

// What of a frame's points the caller of PointPipeline::Frame reads on the host: all of them;
// the hologram points only (the GPU's rays may keep the scene points on the device:
// Scatterer::Scatter's hostPoints); or none (the GPU's rays may keep the hologram points there
// too, FramePoints::deviceOnly, which DeviceRays::DownloadFrame brings on demand); or none
// yet: as None, and the GPU's rays may leave their submission unwaited
// (FramePoints::projectionPending) until the caller's FinishFrame.
enum class HostPoints { All, Hologram, None, NoneLater };

class PointPipeline {
  public:
    // Loads options.scene.file, or the demo scene when it is empty.
    explicit PointPipeline(const RunOptions& options, const LoadOptions& load = {});
    PointPipeline(Scene scene, const RunOptions& options, const LoadOptions& load = {});
    ~PointPipeline();

    // Frame f: scattered, shaded, assigned and projected points. Runs on render.threads
    // threads (0: all). The same options and frame give the same points, whatever the
    // thread count.
    FramePoints Frame(int frame, PointStats* stats = nullptr) const;
    // The same into `out`, reusing its buffers (use one FramePoints for all frames), with only
    // `host` of the points sure to be on the host (HostPoints): the renderer's point source
    // asks for none. With `occlusion` and the GPU's rays, the occlusion rays of the frame's
    // points are cast in the projection's submission (DeviceRays::ShadeAndProject,
    // occlusion->cast set); on the CPU they are left to the caller.
    void Frame(int frame, FramePoints& out, PointStats* stats = nullptr, HostPoints host = HostPoints::All,
               JoinedOcclusion* occlusion = nullptr) const;
    // After Frame with HostPoints::NoneLater left out.projectionPending: waits for the GPU's
    // rays and completes `stats` (Frame's) and `occlusion` (cast, its counts) as Frame would
    // have, with its checks and warnings; nothing where the frame is not pending.
    void FinishFrame(FramePoints& out, PointStats* stats, JoinedOcclusion* occlusion) const;

    const Scene& GetScene() const { return scene_; }
    const Camera& GetCamera() const { return camera_; }
    const Lighting& GetLighting() const { return lighting_; }
    const RayTracer& Tracer() const { return *tracer_; }
    const Scatterer& GetScatterer() const { return *scatterer_; }
    const RunOptions& Options() const { return options_; }
    // The occlusion rays' settings of frame f: render.seed, the frame, the lights' shadow bias,
    // the channels' cone radii (OcclusionConeRadii).
    OcclusionSettings FrameOcclusion(uint64_t frame) const;
    // The GPU's rays (render.rays, docs/gpu.md "Rays"), or nullptr where Embree casts them;
    // chosen when the pipeline is built. The shading's shadow rays and the point source's
    // occlusion rays go there.
    DeviceRays* GpuRays() const { return gpuRays_.get(); }

  private:
    void Warn(const std::string& message) const;
    static void AddDeviceProjection(PointStats& local, Stats& device, const ShadeStats& shading, double both);
    void FrameDone(int frame, const FramePoints& out, PointStats& local) const;

    RunOptions options_;
    LoadOptions load_;
    Scene scene_;
    Camera camera_;
    Lighting lighting_;
    std::unique_ptr<tbb::task_arena> arena_;
    std::unique_ptr<RayTracer> tracer_;
    std::unique_ptr<Scatterer> scatterer_;
    std::shared_ptr<DeviceRays> gpuRays_;
    mutable std::atomic<bool> warnedEmpty_{false}, warnedBlack_{false};
};

}  // namespace holo
