// Rays on the GPU (render.rays, docs/gpu.md "Rays"), behind an interface that needs no Vulkan
// headers, so that the point sources compile the same with or without HOLO_VULKAN. The
// occlusion rays of the splatting stage come first (16 per point, the largest ray cost):
// the same rays as splat/occlusion.cpp ComputeSegmentMasks, cast against the scene's
// acceleration structures on the device; then the shadow rays of the diffuse shading
// (shade/shade.cpp Shade).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"
#include "holo/scene/ray_tracer.h"
#include "holo/scene/scene.h"
#include "holo/shade/shade.h"
#include "holo/splat/occlusion.h"
#include "holo/util/stats.h"

namespace holo {

class DeviceRays {
  public:
    virtual ~DeviceRays() = default;
    // ComputeSegmentMasks on the device: the same arguments, masks and counts. Adds the
    // device's time of the rays to `stats` as gpu_occlusion (GPU timestamps) when given.
    virtual OcclusionStats SegmentMasks(const Camera& camera, const ScenePoints& points,
                                        const uint8_t* channels, const OcclusionSettings& settings,
                                        std::vector<uint16_t>& masks, Stats* stats) = 0;
    // shade/shade.cpp Shade on the device: points.radiance from position, normal and albedo,
    // points.shaded set. Adds gpu_shade (GPU timestamps) to `stats` when given.
    virtual ShadeStats Shade(const Lighting& lighting, ScenePoints& points, Stats* stats) = 0;
    // Closest hits, as RayTracer::Intersect: hits[i] for rays[i] (t, the barycentrics u, v,
    // primId; primId Hit::kNone for a miss; the geometric normal is not filled). Adds
    // gpu_intersect (GPU timestamps) to `stats` when given.
    virtual void Intersect(std::span<const Ray> rays, std::span<Hit> hits, Stats* stats) = 0;
    // The scene changed (not the camera): refit or rebuild the acceleration structures.
    virtual void UpdateScene(const Scene& scene) = 0;
    virtual std::string DeviceName() const = 0;
    // How the occlusion rays are cast: "ray-tracing pipeline" (the default, every device with
    // ray tracing), "ray queries" (HOLO_VULKAN_RAY_QUERY=1 where the device has them), or with
    // HOLO_VULKAN_RAY_QUERY=1 on a device without them the pipeline and why.
    virtual std::string OcclusionPath() const = 0;
};

// The GPU's rays against `scene`, or nullptr with `why` saying why not (a build
// without HOLO_VULKAN, no Vulkan device, a device without ray tracing).
std::unique_ptr<DeviceRays> MakeDeviceRays(const Scene& scene, std::string& why);

}  // namespace holo
