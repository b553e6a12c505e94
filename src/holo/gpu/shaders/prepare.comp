#version 460
// The splat's preparation on the device (docs/gpu.md "Preparation on the device"), one
// invocation per point, in two passes of the same shader (push constant `pass`):
//  0  prepare: the point's recording plane (RecordingPlanes::PlaneOf), its disk on that plane
//     by disk_math.h PrepareDiskAt (the CPU's own double arithmetic: centre, radius, base phase,
//     series, energy; the amplitude first times occlusion_math.h VisibilityWeight of the mask
//     where GpuPrepareFrame::visibilityWeight asks), written as a GpuDisk; then the 16 x 16
//     tiles it reaches (ForEachDiskTile: PixelRange, DiskReachesTile) counted per bin (plane
//     slot, tile), and the points that reach any tile counted at counts[bins];
//     Each workgroup also sums its points' PointWrpEnergy (assign_math.h, times the visible
//     segments' share) per channel in point order, as EstimateWrpEnergy's blocks of
//     kWrpEnergyBlock = HOLO_PREPARE_GROUP points do on the host (the colour balance);
//  1  bin: after the exclusive scan of the counts (scan.comp), the point's index written into
//     each of its bins at the bin's cursor (atomic, so in no particular order: sort.comp puts
//     each bin back in point order, the order the CPU adds disks in).
// With GpuPrepareFrame::drawLists (render.splat = "mesh") the tiles are not binned: the mesh
// path draws each recording-plane slot's disks from a draw list in point order (the host's
// draw list's order). Pass 0 then also counts each workgroup's drawn points (those that reach
// a tile) per slot, at drawCounts[slot G + group] (G workgroups); scan.comp turns those into
// offsets (drawOffsets: slot s's list starts at drawOffsets[s G], the workgroups' points after
// one another); pass 1 writes each drawn point at its workgroup's offset plus its rank among
// the workgroup's earlier points of its slot; pass 3, one invocation per draw (drawChunks a
// slot), writes each draw's range of its slot's list (at most drawDisks disks) and its
// indirect command (VkDrawMeshTasksIndirectCommandEXT: the workgroups of HOLO_FAN_DISKS), so
// that the draws need no count from the host.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/project/assign_math.h"
#include "holo/splat/disk_math.h"
#include "holo/splat/occlusion_math.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/gpu_rays.h"

layout(local_size_x = HOLO_PREPARE_GROUP) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { GpuPrepareFrame frame; };
layout(std430, set = 0, binding = 1) readonly buffer Points { GpuProjectedPoint points[]; };
// The segment masks (GpuPrepareFrame::hasMasks): two 16-bit masks a word, point 2 w in the low
// half (the host's uint16 array as it lies), or one a word (the occlusion rays' own buffer).
layout(std430, set = 0, binding = 2) readonly buffer Masks { uint masks[]; };
layout(std430, set = 0, binding = 3) buffer Disks { GpuDisk disks[]; };
layout(std430, set = 0, binding = 4) buffer Counts { uint counts[]; };  // bins + 1
layout(std430, set = 0, binding = 5) buffer Cursor { uint cursor[]; };  // bins
layout(std430, set = 0, binding = 6) writeonly buffer TileDisks { uint tileDisks[]; };
// Pass 0: each workgroup's energy per channel, three doubles a workgroup.
layout(std430, set = 0, binding = 7) writeonly buffer Energy { double energy[]; };
// The mesh path's draw lists (drawLists): the counts, their scan, the lists.
layout(std430, set = 0, binding = 8) writeonly buffer DrawCounts { uint drawCounts[]; };
layout(std430, set = 0, binding = 9) readonly buffer DrawOffsets { uint drawOffsets[]; };
layout(std430, set = 0, binding = 10) writeonly buffer DrawList { uint drawList[]; };
layout(std430, set = 0, binding = 11) writeonly buffer DrawRanges { uvec2 drawRanges[]; };
layout(std430, set = 0, binding = 12) writeonly buffer DrawCommands { uint drawCommands[]; };

shared double groupEnergy[HOLO_PREPARE_GROUP];
shared uint groupChannel[HOLO_PREPARE_GROUP];
shared uint groupSlot[HOLO_PREPARE_GROUP];  // the drawn points' slots, kNotDrawn for the others

const uint kNotDrawn = 0xFFFFFFFFu;

layout(push_constant) uniform Push { uint pass; } pc;

DiskOptics OpticsOf(uint c) {
    DiskOptics o;
    o.wavelength = frame.optics[c].wavelength;
    o.pitch = frame.optics[c].pitch;
    o.radiusScale = frame.optics[c].radiusScale;
    o.tanThetaMax = frame.optics[c].tanThetaMax;
    o.inverseR = frame.optics[c].inverseR != 0u;
    o.allowSeries = frame.optics[c].allowSeries != 0u;
    o.energyAmplitude = frame.optics[c].energyAmplitude != 0u;
    return o;
}

// ForEachDiskTile (psf.h): counts the disk's tiles (pass 0) or writes the point into them
// (pass 1), or neither (pass 2); returns how many tiles it reaches (pass 2: 1 at the first).
uint VisitTiles(uint p, GpuDisk disk, uint pass) {
    if ((disk.flags & 0xFFFFu) == 0u) return 0u;
    int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
    if (!PixelRange(disk.column, disk.radius, frame.gridWidth, i0, i1)) return 0u;
    if (!PixelRange(disk.row, disk.radius, frame.gridHeight, j0, j1)) return 0u;
    const uint base = disk.slot * uint(frame.tileCount);
    uint tiles = 0u;
    for (int ty = j0 / HOLO_SPLAT_TILE; ty <= j1 / HOLO_SPLAT_TILE; ++ty) {
        const int rowLo = ty * HOLO_SPLAT_TILE, rowHi = min(frame.gridHeight, rowLo + HOLO_SPLAT_TILE) - 1;
        for (int tx = i0 / HOLO_SPLAT_TILE; tx <= i1 / HOLO_SPLAT_TILE; ++tx) {
            const int colLo = tx * HOLO_SPLAT_TILE, colHi = min(frame.gridWidth, colLo + HOLO_SPLAT_TILE) - 1;
            if (!DiskReachesTile(disk.column, disk.row, disk.radiusSquared, colLo, colHi, rowLo, rowHi)) continue;
            if (pass == 2u) return 1u;
            const uint bin = base + uint(ty * frame.tilesX + tx);
            if (pass == 0u) {
                atomicAdd(counts[bin], 1u);
            } else {
                // Inside the bins' buffer (scan.comp bounds the offsets by it): a frame that
                // outgrows it is recorded again, grown (vulkan_frame.cpp, the joined preparation).
                const uint at = atomicAdd(cursor[bin], 1u);
                if (at < frame.binCapacity) tileDisks[at] = p;
            }
            ++tiles;
        }
    }
    return tiles;
}

// Pass 0 for point p: its disk, written and counted; returns its energy (channel in `c`, the
// slot it is drawn in, or kNotDrawn, in `drawnSlot`).
double Prepare(uint p, out uint c, out uint drawnSlot) {
    const GpuProjectedPoint point = points[p];
    c = min(point.channel, 2u);
    // RecordingPlanes::PlaneOf: the first plane whose midpoint with the next lies beyond the point.
    int k = 0;
    while (k + 1 < int(frame.planeCount) && point.depth > 0.5 * (frame.planeDepths[k] + frame.planeDepths[k + 1])) ++k;
    // hasMasks 1: the host's uint16 array as it lies; 2: the occlusion rays' buffer, a word each.
    uint mask = kAllSegments;
    if (frame.hasMasks == 1u) mask = (masks[p >> 1u] >> (16u * (p & 1u))) & 0xFFFFu;
    if (frame.hasMasks == 2u) mask = masks[p] & 0xFFFFu;
    // render.visibility_weight on the projection's own points (ApplyVisibilityWeights): the
    // point's own mask, before PrepareDiskAt turns it for a plane the point lies beyond. A float
    // product, as the host's; `precise`, so that it is rounded before it reaches the double maths.
    precise float amplitude = point.amplitude;
    if (frame.visibilityWeight != 0u) amplitude = point.amplitude * VisibilityWeight(mask);
    // PlaneGeometry ColumnOf, RowOf.
    const double column = point.x / frame.pitch + 0.5 * double(frame.gridWidth - 1);
    const double row = 0.5 * double(frame.gridHeight - 1) - point.y / frame.pitch;
    const PreparedDisk prepared = PrepareDiskAt(OpticsOf(c), column, row, point.depth - frame.planeDepths[k],
                                                amplitude, point.phase, mask);
    const GpuDisk disk = GpuDiskOf(prepared, uint(k) * 3u + c);
    disks[p] = disk;
    const bool drawn = VisitTiles(p, disk, 0u) != 0u;
    if (drawn) atomicAdd(counts[frame.planeCount * 3u * uint(frame.tileCount)], 1u);
    drawnSlot = drawn ? disk.slot : kNotDrawn;
    // EstimateWrpEnergy's term: the weighted amplitude, the depth from the WRP, the raw mask.
    precise double e = PointWrpEnergy(amplitude, point.depth, frame.optics[c].energyAmplitude == 0u,
                                      frame.optics[c].inverseR != 0u, frame.optics[c].radiusScale,
                                      frame.energyTanThetaMax[c], frame.optics[c].pitch);
    if (frame.hasMasks != 0u) e *= double(bitCount(mask)) / double(kDiskSegments);
    return e;
}

// Pass 3: draw i, the chunk i % drawChunks of slot i / drawChunks's list.
void WriteDraw(uint i) {
    if (i >= frame.planeCount * 3u * frame.drawChunks) return;
    const uint slot = i / frame.drawChunks, chunk = i % frame.drawChunks;
    // Slot s's list: [drawOffsets[s G], drawOffsets[(s + 1) G]); the last ends at the total.
    const uint begin = drawOffsets[slot * frame.drawGroups], end = drawOffsets[(slot + 1u) * frame.drawGroups];
    const uint first = begin + min(chunk * frame.drawDisks, end - begin);
    const uint count = min(end - first, frame.drawDisks);
    drawRanges[i] = uvec2(first, count);
    drawCommands[3u * i] = (count + uint(HOLO_FAN_DISKS) - 1u) / uint(HOLO_FAN_DISKS);
    drawCommands[3u * i + 1u] = 1u;
    drawCommands[3u * i + 2u] = 1u;
}

void main() {
    if (pc.pass == 3u) {
        WriteDraw(gl_GlobalInvocationID.x);
        return;
    }
    const uint p = gl_WorkGroupID.y * frame.launchWidth + gl_GlobalInvocationID.x;
    const bool inside = gl_GlobalInvocationID.x < frame.launchWidth && p < frame.count;
    const uint lane = gl_LocalInvocationID.x;
    // The workgroup's points are points [64 w, 64 w + 64): launchWidth is a multiple of 64
    // wherever there is more than one row.
    const uint group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    const uint groups = gl_NumWorkGroups.x * gl_NumWorkGroups.y;
    if (pc.pass == 1u) {
        if (frame.drawLists == 0u) {
            if (inside) VisitTiles(p, disks[p], 1u);
            return;
        }
        // The point's place in its slot's draw list: its workgroup's offset and its rank there.
        uint slot = kNotDrawn;
        if (inside) {
            const GpuDisk disk = disks[p];
            if (VisitTiles(p, disk, 2u) != 0u) slot = disk.slot;
        }
        groupSlot[lane] = slot;
        barrier();
        if (slot == kNotDrawn) return;
        uint rank = 0u;
        for (uint j = 0u; j < lane; ++j) rank += groupSlot[j] == slot ? 1u : 0u;
        drawList[drawOffsets[slot * groups + group] + rank] = p;
        return;
    }
    uint c = 3u, slot = kNotDrawn;  // none: outside the points
    double e = 0.0;
    if (inside) e = Prepare(p, c, slot);
    groupEnergy[lane] = e;
    groupChannel[lane] = c;
    groupSlot[lane] = slot;
    barrier();
    // One invocation per channel sums the energies in order; with the draw lists one per slot
    // counts the slot's drawn points.
    if (lane < 3u) {
        double sum = 0.0;
        for (uint j = 0u; j < HOLO_PREPARE_GROUP; ++j)
            if (groupChannel[j] == lane) sum += groupEnergy[j];
        energy[group * 3u + lane] = sum;
    }
    if (frame.drawLists != 0u && lane < frame.planeCount * 3u) {
        uint drawnHere = 0u;
        for (uint j = 0u; j < HOLO_PREPARE_GROUP; ++j) drawnHere += groupSlot[j] == lane ? 1u : 0u;
        drawCounts[lane * groups + group] = drawnHere;
    }
}
