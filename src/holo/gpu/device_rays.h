// Rays on the GPU (render.rays, docs/gpu.md "Rays"), behind an interface that needs no Vulkan
// headers, so that the point sources compile the same with or without HOLO_VULKAN. The
// occlusion rays of the splatting stage come first (16 per point, the largest ray cost):
// the same rays as splat/occlusion.cpp ComputeSegmentMasks, cast against the scene's
// acceleration structures on the device; then the shadow rays of the diffuse shading
// (shade/shade.cpp Shade); then the scatterers' primary rays, made on the device too; and the
// projection after the shading (project/project.cpp AssignAndProject), which casts no rays but
// reads the shading's points where they are.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "holo/project/project.h"
#include "holo/scatter/image_sampling_math.h"
#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"
#include "holo/scene/ray_tracer.h"
#include "holo/scene/scene.h"
#include "holo/shade/shade.h"
#include "holo/splat/occlusion.h"
#include "holo/util/stats.h"

namespace holo {

// The primary rays of a scatterer, made on the device by the formulas the CPU runs
// (scatter/image_sampling_math.h, scene/camera_math.h), of one of two kinds:
//  samples     (pixelGrid false) the raycast scatterer's: sample i's image position by
//              `sampling` (with its foveated CDF table `foveaCdf`) and its lens point on the
//              circle of confusion, from the streams of the frame key `frameKey`
//              (RandomFrameKey(seed, frame));
//  pixel grid  the gbuffer's and viewports:K's: pixel p = j width + i through the centre of
//              pixel (i, j) of a width x height view, from the lens offset (lensX, lensY)
//              along the camera's right and up; or, with viewLenses (lens offsets in pairs),
//              one such view per pair, view v's pixels at v width height + p.
struct PrimaryRays {
    bool pixelGrid = false;
    ImageSampling sampling{};
    std::span<const double> foveaCdf;
    uint64_t frameKey = 0;
    int width = 0, height = 0;
    double lensX = 0.0, lensY = 0.0;
    std::span<const double> viewLenses;  // at most kMaxPrimaryViews pairs
};
inline constexpr std::size_t kMaxPrimaryViews = 256;  // viewports:16

// One primary ray's sample and closest hit.
struct PrimarySample {
    Hit hit;             // t, the barycentrics u, v, primId (Hit::kNone: a miss); no normal
    float ndcX, ndcY;    // the image position
    float weight;        // ImageSample::weight (1 on a pixel grid)
    float lensX, lensY;  // the lens point along the camera's right and up
    float dx, dy, dz;    // the ray's direction, lens point to image-plane point
};

// The occlusion rays of a frame cast in DeviceRays::ShadeAndProject's submission, right after
// the projection, on the points it wrote (FrameSegmentMasks' rays, without their own
// submission): their settings in, their masks and counts out.
struct JoinedOcclusion {
    OcclusionSettings settings;
    // Filled where the hologram points come to the host; left empty where they stay on the
    // device (frame.deviceOnly: DownloadFrame brings both).
    std::vector<uint16_t>* masks = nullptr;
    OcclusionStats stats;  // the rays cast and the segments culled
    bool cast = false;     // set where they were cast (else the caller casts them)
};

class DeviceRays {
  public:
    virtual ~DeviceRays() = default;
    // ComputeSegmentMasks on the device: the same arguments, masks and counts. Adds the
    // device's time of the rays to `stats` as gpu_occlusion (GPU timestamps) when given.
    virtual OcclusionStats SegmentMasks(const Camera& camera, const ScenePoints& points,
                                        const uint8_t* channels, const OcclusionSettings& settings,
                                        std::vector<uint16_t>& masks, Stats* stats) = 0;
    // shade/shade.cpp Shade on the device: points.radiance from position, normal and albedo,
    // points.shaded set; where points.deviceCopy names this device's copy of them
    // (PrimaryPoints), they are read there, else packed and uploaded. Adds gpu_shade (GPU
    // timestamps) to `stats` when given.
    virtual ShadeStats Shade(const Lighting& lighting, ScenePoints& points, Stats* stats) = 0;
    // SegmentMasks of `frame`'s points (frame.scene, frame.hologram.channel, frame.camera):
    // where frame.deviceCopy names this device's last projection, the rays read the points
    // it wrote on the device (no upload); else, or with HOLO_VULKAN_HOST_POINTS=1, they are
    // packed and uploaded as SegmentMasks does. Where the frame's hologram points are on the
    // device only (frame.deviceOnly), so are the masks: `masks` is left empty (DownloadFrame
    // brings them); the culled segments are counted on the device either way. Counts the
    // points uploaded in `stats` as occlusion_points_uploaded when given.
    virtual OcclusionStats FrameSegmentMasks(const FramePoints& frame, const OcclusionSettings& settings,
                                             std::vector<uint16_t>& masks, Stats* stats) = 0;
    // Shade (where frame.scene is not shaded yet; else its radiances go up) and then
    // AssignAndProject on the device (gpu/shaders/project.comp: assign_math.h's formulas, the
    // CPU's random streams), reading the positions, weights and radiances the shading left on
    // the device: fills frame.hologram and frame.diskRadius from frame.scene, frame.frame
    // and frame.camera with `constants` (ProjectConstantsOf(options, frame.frame)). Adds
    // gpu_shade and gpu_project (GPU timestamps), and the host's wall time of the projection's
    // part (dispatch and read-back) as `project`, to `stats` when given. Also writes the
    // points as the occlusion rays read them, and sets frame.deviceCopy. Without `hostPoints`
    // the hologram points stay on the device: frame.hologram and frame.diskRadius are left
    // empty and frame.deviceOnly is their count (DownloadFrame brings them), unless a point
    // fails the splat's checks (CheckHologramPoints) or none has light, which the projection
    // flags: then, or with HOLO_VULKAN_HOST_POINTS=1, they come back as with `hostPoints`.
    // Where frame.scene are PrimaryPoints' still recorded (see there), their primary rays and
    // surface pass join the shading and the projection in one submission, and their device
    // time is added to `stats` as gpu_scatter. With `occlusion`, the occlusion rays of the
    // projected points join the submission too (JoinedOcclusion; gpu_occlusion to `stats`),
    // but with HOLO_VULKAN_HOST_POINTS=1, where they are left to FrameSegmentMasks on the
    // host's points. With `later` and without `hostPoints`, the submission is not waited for
    // (unless HOLO_VULKAN_RAYS_WAIT=1, or unset on a CPU device): frame.projectionPending is
    // then set, frame.deviceOnly is the points' bound (the sample count, where the device finds
    // the count: the hits', viewports:K's drawn points' (0 without light); it publishes where
    // it holds it, VulkanContext's DeviceFramePoints), and
    // FinishProjection returns what this would have (the shading's and the occlusion rays'
    // counts, the device times; the points brought back where they fail a check or have no
    // light), so that the splat can be recorded while the rays run. Every other call waits for
    // such a submission first.
    virtual ShadeStats ShadeAndProject(const Lighting& lighting, FramePoints& frame,
                                       const ProjectConstants& constants, Stats* stats, bool hostPoints,
                                       JoinedOcclusion* occlusion, bool later) = 0;
    // The rest of a ShadeAndProject left pending (frame.projectionPending, cleared): its
    // ShadeStats, its stats added to `stats`, its occlusion counts into `occlusion` (cast set),
    // frame.deviceOnly the points' count (0 where they came back).
    virtual ShadeStats FinishProjection(FramePoints& frame, Stats* stats, JoinedOcclusion* occlusion) = 0;
    // The hologram points of frame.deviceCopy, this device's last projection, into
    // frame.hologram and frame.diskRadius (frame.deviceOnly 0 after), and with `masks` the
    // occlusion rays' masks of them (FrameSegmentMasks cast on them). Adds gpu_download (GPU
    // timestamps) and hologram_points_read_back to `stats` when given.
    virtual void DownloadFrame(FramePoints& frame, std::vector<uint16_t>* masks, Stats* stats) = 0;
    // Closest hits, as RayTracer::Intersect: hits[i] for rays[i] (t, the barycentrics u, v,
    // primId; primId Hit::kNone for a miss; the geometric normal is not filled). Adds
    // gpu_intersect (GPU timestamps) to `stats` when given.
    virtual void Intersect(std::span<const Ray> rays, std::span<Hit> hits, Stats* stats) = 0;
    // `count` primary rays made and traced on the device (samples[i] for ray i; a pixel grid
    // has width x height). Adds gpu_scatter (GPU timestamps) to `stats` when given.
    virtual void PrimaryHits(const Camera& camera, const PrimaryRays& rays, std::size_t count,
                             std::vector<PrimarySample>& samples, Stats* stats) = 0;
    // The raycast scatterer's primary rays (rays.pixelGrid false) made and traced as
    // PrimaryHits does, and their hits made into surface points on the device as the host's
    // StoreHit makes them (gpu/shaders/surface.comp, scene/surface_math.h: position, normals
    // turned to the eye, albedo; misses dropped, the hits in sample order). With
    // rays.pixelGrid (one view: the gbuffer's), the rays are the view's pixels and each of the
    // `count` samples takes pixel UniformIndexOf(its RandomPurpose::GbufferPixel bits under
    // rays.frameKey, pixels), as Scatterer::Gbuffer draws them on the host. With
    // rays.viewLenses (viewports:K's views), every ray is a point at its own index (`count`
    // rays), a miss one with zero position, normals and albedo, as the host stores it.
    // points.deviceCopy names the device's copy, which Shade and ShadeAndProject then read
    // where it is instead of uploading the points; `points` holds them too (unshaded) with
    // `hostPoints`, or is left empty without it (the device keeps their count, and the
    // projection's hologram points are as many; HOLO_VULKAN_HOST_POINTS=1 reads them back all
    // the same, since the occlusion rays then take the host's). Adds gpu_scatter (GPU
    // timestamps) and surface_points_read_back (the points read back) to `stats` when given.
    // Without `hostPoints` the rays are recorded but not yet submitted: ShadeAndProject on
    // these points (the raycast's, the gbuffer's: their hits' count staying on the device
    // until its end) or DrawViewPoints on them (viewports:K's views) joins them, and any other
    // call submits them first, adding their device time to its stats as gpu_scatter. False, with `points` untouched, where the device does not make them (the scene's mesh
    // beyond one buffer's range, or HOLO_VULKAN_HOST_SURFACES=1): the caller takes PrimaryHits
    // and StoreHit then.
    virtual bool PrimaryPoints(const Camera& camera, const PrimaryRays& rays, std::size_t count,
                               ScenePoints& points, bool hostPoints, Stats* stats) = 0;
    // viewports:K's points drawn on the device (gpu/shaders/viewdraw.comp) from `views`, the
    // views PrimaryPoints made there (rays.viewLenses, without hostPoints) and Shade shaded
    // there: `count` samples under `frameKey` (RandomFrameKey(seed, frame)), each taking a view
    // pixel by scatter/viewport_math.h's distribution over the views' luminance and weight, as
    // Scatterer::Viewports draws them on the host (the same pixels and weights), a copy of its
    // point and radiance. `points` is left empty on the host, shaded, with points.deviceCopy
    // naming the device's copy, which ShadeAndProject reads where it is (none where no view
    // pixel has light, as on the host). With `lighting`, views not yet shaded are shaded first,
    // in the same commands, and views PrimaryPoints left recorded join them too. Where the
    // drawn points fit the shading's buffers, the commands are left recorded for
    // ShadeAndProject on `points` to join (one submission a frame): it adds their device times
    // (gpu_scatter, gpu_shade) to its stats and the views' shadow rays to its ShadeStats, and
    // drops the frame's points where the draw found no light; any other call submits them
    // first (their shadow rays to its `stats` as shadow_rays). Else they are submitted here,
    // gpu_scatter, gpu_shade and shadow_rays added to `stats` when given. False, with `points`
    // untouched, where `views` are not on the device only, or not shaded without `lighting`:
    // the caller draws on the host then.
    virtual bool DrawViewPoints(const ScenePoints& views, const Lighting* lighting, uint64_t frameKey,
                                std::size_t count, ScenePoints& points, Stats* stats) = 0;
    // The scene changed (not the camera): refit or rebuild the acceleration structures.
    virtual void UpdateScene(const Scene& scene) = 0;
    virtual std::string DeviceName() const = 0;
    // The submissions the rays have made since they were made, each waited for on the host,
    // before the call returns or (ShadeAndProject's `later`) by FinishProjection
    // (timings.json "ray_submissions": a frame's).
    virtual uint64_t Submissions() const = 0;
    // How the occlusion rays are cast: "ray-tracing pipeline" (the default, every device with
    // ray tracing), "ray queries" (HOLO_VULKAN_RAY_QUERY=1 where the device has them), or with
    // HOLO_VULKAN_RAY_QUERY=1 on a device without them the pipeline and why.
    virtual std::string OcclusionPath() const = 0;
};

// The GPU's rays against `scene`, or nullptr with `why` saying why not (a build
// without HOLO_VULKAN, no Vulkan device, a device without ray tracing).
std::unique_ptr<DeviceRays> MakeDeviceRays(const Scene& scene, std::string& why);

}  // namespace holo
