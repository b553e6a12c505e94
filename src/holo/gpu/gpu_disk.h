// The layout of the buffers the Vulkan splat shader reads, shared by C++ (vulkan_frame.cpp)
// and GLSL (shaders/splat.comp) so that the two cannot disagree on a field's offset.
// GpuDisk is PreparedDisk (splat/psf.h) as the host prepared it, with the row- and
// fragment-level constants the shader needs and nothing else; std430 layout, 120 bytes.
#ifndef HOLO_GPU_GPU_DISK_H
#define HOLO_GPU_GPU_DISK_H

#ifdef __cplusplus
#include <cstdint>
namespace holo {
#define HOLO_GPU_UINT uint32_t
#else
#define HOLO_GPU_UINT uint
#endif

// Tile of the WRP one workgroup owns (pixels a side); the shader's local size.
#define HOLO_SPLAT_TILE 16
// Disks whose row constants a workgroup prepares together in shared memory.
#define HOLO_SPLAT_BATCH 16
// GpuDisk.flags: bits 0-15 the visible-segment mask, then these.
#define HOLO_DISK_INVERSE_R 0x10000u

struct GpuDisk {
    double column, row;     // centre on the grid, fractional pixel indices
    double radiusSquared;   // (rho_max / p)^2
    double baseTurns;       // (k d' + phi) / 2 pi reduced, plus the series' constant
    double phase[4];        // series in s = rho^2 / p^2 (PreparedDisk::phase)
    double amplitude[4];    // PreparedDisk::amplitude
    float depthPixels;      // d' / p, exact form
    float depthSquared;     // (d' / p)^2 rounded from double, exact form
    float pitchTurns;       // p / lambda, exact form
    int phaseTerms;         // 0..4, or -1 for the exact form
    HOLO_GPU_UINT flags;    // segment mask | HOLO_DISK_INVERSE_R
    HOLO_GPU_UINT padding;  // std430 rounds the struct to 8 bytes
};

#ifdef __cplusplus
static_assert(sizeof(GpuDisk) == 120, "GpuDisk must match the std430 layout of splat.comp");
}  // namespace holo
#endif
#undef HOLO_GPU_UINT

#endif  // HOLO_GPU_GPU_DISK_H
