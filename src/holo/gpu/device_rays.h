// Rays on the GPU (render.rays, docs/gpu.md "Rays"), behind an interface that needs no Vulkan
// headers, so that the point sources compile the same with or without HOLO_VULKAN. The
// occlusion rays of the splatting stage come first (16 per point, the largest ray cost):
// the same rays as splat/occlusion.cpp ComputeSegmentMasks, cast against the scene's
// acceleration structures on the device.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"
#include "holo/scene/scene.h"
#include "holo/splat/occlusion.h"
#include "holo/util/stats.h"

namespace holo {

class DeviceOcclusion {
  public:
    virtual ~DeviceOcclusion() = default;
    // ComputeSegmentMasks on the device: the same arguments, masks and counts. Adds the
    // device's time of the rays to `stats` as gpu_occlusion (GPU timestamps) when given.
    virtual OcclusionStats SegmentMasks(const Camera& camera, const ScenePoints& points, const uint8_t* channels,
                                        const OcclusionSettings& settings, std::vector<uint16_t>& masks,
                                        Stats* stats) = 0;
    // The scene changed (not the camera): refit or rebuild the acceleration structures.
    virtual void UpdateScene(const Scene& scene) = 0;
    virtual std::string DeviceName() const = 0;
};

// The GPU's occlusion rays against `scene`, or nullptr with `why` saying why not (a build
// without HOLO_VULKAN, no Vulkan device, a device without ray tracing).
std::unique_ptr<DeviceOcclusion> MakeDeviceOcclusion(const Scene& scene, std::string& why);

}  // namespace holo
