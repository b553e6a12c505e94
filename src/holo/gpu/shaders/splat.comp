#version 450
// Splats prepared disks (splat/psf.h, prepared on the host) onto the recording planes (K
// planes of three channels, plane k of channel c at index 3 k + c, hologram.wrp): one
// workgroup per 16 x 16 tile and plane, one thread per pixel. The host binned the
// disks into tiles in point order (as the CPU's SplatPrepared does), so each pixel adds its
// disks in the CPU's order in registers and writes its value once: no atomics, no clear.
// The per-row constants (splat_row.glsl PrepareRow: psf.h RowConstantsAt, DiskRowAt, the
// segment boundaries of VisibleRunsMasked) are computed in double, once per (disk, tile row),
// shared by the row's 16 pixels through shared memory; the per-fragment formula
// (splat_fragment.glsl FragmentAt) is psf.h FragmentValue in float. The mesh path
// (diskfan.mesh, diskpixel.frag) runs the same two functions.
#extension GL_GOOGLE_include_directive : require

#include "holo/splat/fragment_math.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/shaders/splat_row.glsl"

layout(local_size_x = HOLO_SPLAT_TILE, local_size_y = HOLO_SPLAT_TILE) in;

layout(std430, set = 0, binding = 0) readonly buffer Disks { GpuDisk disks[]; };
// tileOffsets[p * tileCount + t] .. [+ 1]: plane p's disks of tile t in tileDisks.
layout(std430, set = 0, binding = 1) readonly buffer TileOffsets { uint tileOffsets[]; };
layout(std430, set = 0, binding = 2) readonly buffer TileDisks { uint tileDisks[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Wrp { vec2 wrp[]; };  // 3 K planes
// Per workgroup (plane p, tile t at p * tileCount + t): the fragments its pixels added
// (pointfield.h KernelStats::fragments: rho <= rho_max and segment visible, inside the grid).
layout(std430, set = 0, binding = 4) writeonly buffer Fragments { uint fragments[]; };

layout(push_constant) uniform Push {
    int gridWidth, gridHeight;
    int tilesX, tileCount;
    int fastTrig;
    uint planeStride;  // gridWidth * gridHeight
    // fragment_math.h kCotEighthPi, kCotQuarterPi, kCotThreeEighthsPi, from the host.
    double cot1, cot2, cot3;
} pc;

shared RowData rows[HOLO_SPLAT_BATCH * HOLO_SPLAT_TILE];
shared uint tileFragments;
#define HOLO_ROW(slot) rows[slot]
#include "holo/gpu/shaders/splat_fragment.glsl"

void main() {
    const uint tile = gl_WorkGroupID.x, plane = gl_WorkGroupID.y;
    const int tileX = int(tile) % pc.tilesX, tileY = int(tile) / pc.tilesX;
    const int lx = int(gl_LocalInvocationID.x), ly = int(gl_LocalInvocationID.y);
    const int i = tileX * HOLO_SPLAT_TILE + lx, j = tileY * HOLO_SPLAT_TILE + ly;
    const uint first = tileOffsets[plane * uint(pc.tileCount) + tile];
    const uint last = tileOffsets[plane * uint(pc.tileCount) + tile + 1u];
    const bool inside = i < pc.gridWidth && j < pc.gridHeight;
    if (lx == 0 && ly == 0) tileFragments = 0u;
    uint count = 0u;
    // The batch slot this thread prepares: disk `slotDisk` of the batch, tile row `slotRow`.
    const int local = ly * HOLO_SPLAT_TILE + lx;
    const int slotDisk = local / HOLO_SPLAT_TILE, slotRow = local % HOLO_SPLAT_TILE;
    vec2 value = vec2(0.0);
    for (uint b = first; b < last; b += HOLO_SPLAT_BATCH) {
        const uint batch = min(uint(HOLO_SPLAT_BATCH), last - b);
        barrier();  // the previous batch is read by every thread
        if (uint(slotDisk) < batch)
            rows[slotDisk * HOLO_SPLAT_TILE + slotRow] =
                PrepareRow(disks[tileDisks[b + uint(slotDisk)]], tileY * HOLO_SPLAT_TILE + slotRow, pc.cot1,
                           pc.cot2, pc.cot3, false);
        barrier();
        for (uint d = 0u; d < batch; ++d) {
            const int slot = int(d) * HOLO_SPLAT_TILE + ly;
            if (i < rows[slot].begin || i >= rows[slot].end) continue;
            if (!SegmentVisible(slot, i)) continue;
            ++count;
            value += FragmentAt(slot, i, pc.fastTrig != 0);
        }
    }
    if (inside) wrp[plane * pc.planeStride + uint(j * pc.gridWidth + i)] = value;
    barrier();  // tileFragments was cleared before any thread adds to it
    if (inside && count != 0u) atomicAdd(tileFragments, count);
    barrier();
    if (lx == 0 && ly == 0) fragments[plane * uint(pc.tileCount) + tile] = tileFragments;
}
