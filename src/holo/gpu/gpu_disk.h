// The layout of the buffers the Vulkan splat shader reads, shared by C++ (vulkan_frame.cpp)
// and GLSL (shaders/splat.comp) so that the two cannot disagree on a field's offset.
// GpuDisk is PreparedDisk (splat/disk_math.h) as the host or the preparation shader
// (shaders/prepare.comp) prepared it, with the row- and fragment-level constants the splat
// needs, its radius and recording-plane slot for the binning; std430 layout, 128 bytes.
// GpuPrepareFrame is what the preparation shader needs of the frame.
#ifndef HOLO_GPU_GPU_DISK_H
#define HOLO_GPU_GPU_DISK_H

#ifdef __cplusplus
#include <cstdint>

#include "holo/splat/disk_math.h"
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
    HOLO_GPU_UINT slot;     // recording-plane slot 3 k + c
    double radius;          // rho_max / p (PreparedDisk::radius: the tile range)
};

// The mesh path's disks per mesh workgroup (diskfan.mesh: 5 x 16 triangles x 3 vertices <= 256),
// and the disks of one draw at most: 65535 workgroups (the least maxMeshWorkGroupCount[0]).
#define HOLO_FAN_DISKS 5
#define HOLO_FAN_CHUNK (65535 * HOLO_FAN_DISKS)

// Recording planes at most (core/options.h kMaxRecordingPlanes).
#define HOLO_PREPARE_MAX_PLANES 16
// Points one preparation workgroup takes.
#define HOLO_PREPARE_GROUP 64
// DiskOptics (disk_math.h) of one channel, the booleans as words.
struct GpuDiskOptics {
    double wavelength, pitch, radiusScale, tanThetaMax;
    HOLO_GPU_UINT inverseR, allowSeries, energyAmplitude, padding;
};
// The frame's constants of the preparation (prepare.comp).
struct GpuPrepareFrame {
    GpuDiskOptics optics[3];
    double planeDepths[HOLO_PREPARE_MAX_PLANES];  // d' of each recording plane, increasing
    double pitch;                                 // the grid's (PlaneGeometry::pitch)
    int gridWidth, gridHeight, tilesX, tileCount;
    HOLO_GPU_UINT count;       // points
    HOLO_GPU_UINT planeCount;  // recording planes (1 for the SLM plane itself)
    HOLO_GPU_UINT hasMasks;    // 0: every segment visible; 1: 16 bits a mask; 2: 32 bits a mask
    HOLO_GPU_UINT launchWidth; // points per row of workgroups (count may exceed 65535 groups)
    // 1: each point's amplitude times VisibilityWeight (occlusion_math.h) of its mask
    // (render.visibility_weight on the device's own points; the host's come weighted).
    HOLO_GPU_UINT visibilityWeight;
    // 1: the mesh path's draw lists instead of the tile bins (prepare.comp)
    HOLO_GPU_UINT drawLists;
    // The tile bins' buffer, in indices: pass 1 writes none beyond it (the joined preparation's
    // frame may outgrow it; its host records the frame again, grown: vulkan_frame.cpp).
    HOLO_GPU_UINT binCapacity;
    // The mesh path's draws (prepare.comp pass 3): per slot, drawChunks draws of at most
    // drawDisks disks of its list (HOLO_FAN_CHUNK, or fewer: MeshDrawDisks); drawGroups: pass
    // 0's and 1's workgroups (the draw lists' offsets are per slot and workgroup).
    HOLO_GPU_UINT drawChunks;
    HOLO_GPU_UINT drawGroups;
    HOLO_GPU_UINT drawDisks;
    // The colour balance's tan(theta_max) per channel (SlmOptions::TanThetaMax, as
    // EstimateWrpEnergy takes it), for each workgroup's sum of PointWrpEnergy (assign_math.h).
    double energyTanThetaMax[3];
};

// The GpuDisk of a prepared disk, where disk_math.h is included (C++: vulkan_frame.cpp; GLSL:
// prepare.comp): the floats rounded as psf.h RowConstantsAt rounds them.
#if defined(HOLO_SPLAT_DISK_MATH_H)
#ifdef __cplusplus
inline
#endif
GpuDisk GpuDiskOf(HOLO_DISK_IN(PreparedDisk) d, HOLO_GPU_UINT slot) {
    GpuDisk g;
    g.column = d.column;
    g.row = d.row;
    g.radiusSquared = d.radiusSquared;
    g.baseTurns = d.baseTurns;
    for (int n = 0; n < kMaxPhaseTerms; ++n) g.phase[n] = d.phase[n];
    for (int n = 0; n < kAmplitudeTerms; ++n) g.amplitude[n] = d.amplitude[n];
    g.depthPixels = float(d.depthPixels);
    g.depthSquared = float(d.depthPixels * d.depthPixels);
    g.pitchTurns = float(d.pitchTurns);
    g.phaseTerms = d.phaseTerms;
    g.flags = HOLO_GPU_UINT(d.segmentMask) | (d.inverseR ? HOLO_DISK_INVERSE_R : 0u);
    g.slot = slot;
    g.radius = d.radius;
    return g;
}
#endif

#ifdef __cplusplus
static_assert(sizeof(GpuDisk) == 128, "GpuDisk must match the std430 layout of splat.comp");
#endif
#ifdef __cplusplus
static_assert(sizeof(GpuDiskOptics) == 48, "GpuDiskOptics must match the std430 layout of prepare.comp");
static_assert(sizeof(GpuPrepareFrame) == 360, "GpuPrepareFrame must match the std430 layout of prepare.comp");
}  // namespace holo
#endif
#undef HOLO_GPU_UINT

#endif  // HOLO_GPU_GPU_DISK_H
