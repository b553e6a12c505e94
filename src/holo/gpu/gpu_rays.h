// The layout of the buffers the GPU's occlusion rays read and write (shaders/occlusion.rgen,
// vulkan_rays.cpp), shared by C++ and GLSL like gpu_disk.h; std430.
#ifndef HOLO_GPU_GPU_RAYS_H
#define HOLO_GPU_GPU_RAYS_H

#ifdef __cplusplus
#include <cstdint>
namespace holo {
#define HOLO_GPU_UINT uint32_t
#else
#define HOLO_GPU_UINT uint
#endif

// One frame's constants. Doubles first: std430 puts a double on 8 bytes.
struct GpuOcclusionFrame {
    double cameraPosition[3];
    double cameraRight[3];
    double cameraUp[3];
    double coneRadius[3];  // per channel, OcclusionCones
    uint64_t frameKey;     // RandomFrameKey(seed, frame)
    uint64_t purpose;      // RandomPurpose::Occlusion
    float bias;            // OcclusionSettings::bias
    HOLO_GPU_UINT count;   // points
    HOLO_GPU_UINT launchWidth;
    HOLO_GPU_UINT padding;
};

// One point: its position, the normal that culls its segments (OcclusionNormal) and its
// channel (the cone).
struct GpuOcclusionPoint {
    float position[3];
    float normal[3];
    HOLO_GPU_UINT channel;
    HOLO_GPU_UINT padding;
};

#ifdef __cplusplus
static_assert(sizeof(GpuOcclusionFrame) == 128, "GpuOcclusionFrame must match the std430 layout of occlusion.rgen");
static_assert(sizeof(GpuOcclusionPoint) == 32, "GpuOcclusionPoint must match the std430 layout of occlusion.rgen");
}  // namespace holo
#endif
#undef HOLO_GPU_UINT

#endif  // HOLO_GPU_GPU_RAYS_H
