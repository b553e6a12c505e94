#version 450
// Splats prepared disks (splat/psf.h, prepared on the host) onto the recording planes (K
// planes of three channels, plane k of channel c at index 3 k + c, hologram.wrp): one
// workgroup per 16 x 16 tile and plane, one thread per pixel. The host binned the
// disks into tiles in point order (as the CPU's SplatPrepared does), so each pixel adds its
// disks in the CPU's order in registers and writes its value once: no atomics, no clear.
// The per-row constants (psf.h RowConstantsAt, DiskRowAt, the segment boundaries of
// VisibleRunsMasked) are computed in double, once per (disk, tile row), shared by the row's
// 16 pixels through shared memory; the per-fragment formula is psf.h FragmentValue in float.
#extension GL_GOOGLE_include_directive : require

#include "holo/splat/fragment_math.h"
#include "holo/gpu/gpu_disk.h"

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

// One disk's constants for one grid row (psf.h RowConstants, DiskRow and the segment
// columns of that row).
struct RowData {
    double column;        // the disk's centre column, for the exact column offset
    float phase[5];
    float amplitude[4];
    float dySquared, depthPixels, depthSquared, pitchTurns;
    int begin, end;       // columns inside the disk
    int boundary[7];      // segment boundary columns (see SegmentVisible)
    uint kind;            // bits 0-15 mask; 16-17 mask test; 18 exact; 19 inverseR
};
const uint kAllVisible = 0u, kCentreRow = 1u, kUpperHalf = 2u, kLowerHalf = 3u;

shared RowData rows[HOLO_SPLAT_BATCH * HOLO_SPLAT_TILE];
shared uint tileFragments;

// psf.h ReduceTurns: x - round(x) in [-1/2, 1/2], by truncation.
double ReduceTurns(double x) {
    double r = x - trunc(x);
    if (r > 0.5LF) r -= 1.0LF;
    if (r < -0.5LF) r += 1.0LF;
    return r;
}

RowData PrepareRow(uint index, int j) {
    RowData r;
    for (int m = 0; m < 5; ++m) r.phase[m] = 0.0;
    for (int m = 0; m < 4; ++m) r.amplitude[m] = 0.0;
    for (int k = 0; k < 7; ++k) r.boundary[k] = 0;
    const double column = disks[index].column;
    r.column = column;
    const uint flags = disks[index].flags;
    const uint mask = flags & 0xFFFFu;
    const int terms = disks[index].phaseTerms;
    const bool inverseR = (flags & HOLO_DISK_INVERSE_R) != 0u;

    // psf.h DiskRowAt.
    const double dyUp = disks[index].row - double(j);
    const double dy2 = dyUp * dyUp;
    const double rest = disks[index].radiusSquared - dy2;
    r.begin = 0;
    r.end = 0;
    if (rest >= 0.0LF) {
        const double halfWidth = sqrt(rest);
        r.begin = int(ceil(column - halfWidth));
        r.end = int(floor(column + halfWidth)) + 1;
    }

    // psf.h RowConstantsAt, in double, then rounded to float.
    r.dySquared = float(dy2);
    r.depthPixels = disks[index].depthPixels;
    r.depthSquared = disks[index].depthSquared;
    r.pitchTurns = disks[index].pitchTurns;
    if (terms < 0) {
        r.phase[0] = float(ReduceTurns(disks[index].baseTurns));
        r.amplitude[0] = float(disks[index].amplitude[0]);
    } else {
        double shifted[5];
        shifted[0] = disks[index].baseTurns;
        for (int n = 1; n <= 4; ++n) shifted[n] = n <= terms ? disks[index].phase[n - 1] : 0.0LF;
        for (int k = 0; k < terms; ++k)
            for (int n = terms - 1; n >= k; --n) shifted[n] += dy2 * shifted[n + 1];
        shifted[0] = ReduceTurns(shifted[0]);
        for (int m = 0; m <= terms; ++m) r.phase[m] = float(shifted[m]);
        if (inverseR) {
            double amplitude[4];
            for (int n = 0; n < 4; ++n) amplitude[n] = disks[index].amplitude[n];
            for (int k = 0; k < 3; ++k)
                for (int n = 2; n >= k; --n) amplitude[n] += dy2 * amplitude[n + 1];
            for (int m = 0; m < 4; ++m) r.amplitude[m] = float(amplitude[m]);
        } else {
            r.amplitude[0] = float(disks[index].amplitude[0]);
        }
    }

    // psf.h VisibleRuns: along a row the polar angle is monotonic, so each segment is one
    // interval of columns, bounded where the row meets the boundary lines dx = dyUp cot(s pi/8).
    const double cot[7] = double[7](pc.cot1, pc.cot2, pc.cot3, 0.0LF, -pc.cot3, -pc.cot2, -pc.cot1);
    uint test = kAllVisible;
    if (mask == 0xFFFFu || (dyUp > 0.0LF && (mask & 0x00FFu) == 0x00FFu) ||
        (dyUp < 0.0LF && (mask & 0xFF00u) == 0xFF00u)) {
        test = kAllVisible;
    } else if (dyUp == 0.0LF) {
        test = kCentreRow;  // dx < 0: segment 8; dx >= 0: segment 0
        r.boundary[0] = int(ceil(column));
    } else if (dyUp > 0.0LF) {
        test = kUpperHalf;  // segment = #{k : i < boundary[k - 1]}
        for (int k = 1; k < 8; ++k) r.boundary[k - 1] = int(floor(column + dyUp * cot[k - 1])) + 1;
    } else {
        test = kLowerHalf;  // segment = 8 + #{k : i >= boundary[k - 1]}
        for (int k = 1; k < 8; ++k) r.boundary[k - 1] = int(ceil(column + dyUp * cot[k - 1]));
    }
    r.kind = mask | (test << 16) | (terms < 0 ? (1u << 18) : 0u) | (inverseR ? (1u << 19) : 0u);
    return r;
}

// Whether column i of the row in rows[slot] lies in a visible segment.
bool SegmentVisible(uint kind, int i, int slot) {
    const uint test = (kind >> 16) & 3u;
    if (test == kAllVisible) return true;
    int segment = 0;
    if (test == kCentreRow) {
        segment = i < rows[slot].boundary[0] ? 8 : 0;
    } else if (test == kUpperHalf) {
        for (int k = 0; k < 7; ++k) segment += i < rows[slot].boundary[k] ? 1 : 0;
    } else {
        segment = 8;
        for (int k = 0; k < 7; ++k) segment += i >= rows[slot].boundary[k] ? 1 : 0;
    }
    return ((kind >> uint(segment)) & 1u) != 0u;
}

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
    float re = 0.0, im = 0.0;
    for (uint b = first; b < last; b += HOLO_SPLAT_BATCH) {
        const uint batch = min(uint(HOLO_SPLAT_BATCH), last - b);
        barrier();  // the previous batch is read by every thread
        if (uint(slotDisk) < batch)
            rows[slotDisk * HOLO_SPLAT_TILE + slotRow] = PrepareRow(tileDisks[b + uint(slotDisk)],
                                                                     tileY * HOLO_SPLAT_TILE + slotRow);
        barrier();
        for (uint d = 0u; d < batch; ++d) {
            const int slot = int(d) * HOLO_SPLAT_TILE + ly;
            if (i < rows[slot].begin || i >= rows[slot].end) continue;
            const uint kind = rows[slot].kind;
            if (!SegmentVisible(kind, i, slot)) continue;
            ++count;
            // psf.h FragmentValue (the vector kernel's operation order).
            const float dx = float(double(i) - rows[slot].column);
            const float q = dx * dx;
            float turns, amplitude;
            if ((kind & (1u << 18)) != 0u) {
                const float s = q + rows[slot].dySquared;
                const float radius = sqrt(s + rows[slot].depthSquared);
                turns = fma(s / (radius + rows[slot].depthPixels), rows[slot].pitchTurns, rows[slot].phase[0]);
                amplitude = (kind & (1u << 19)) != 0u ? rows[slot].amplitude[0] / max(radius, 0.5)
                                                       : rows[slot].amplitude[0];
            } else {
                turns = rows[slot].phase[4];
                for (int m = 3; m >= 0; --m) turns = fma(turns, q, rows[slot].phase[m]);
                amplitude = rows[slot].amplitude[3];
                for (int m = 2; m >= 0; --m) amplitude = fma(amplitude, q, rows[slot].amplitude[m]);
            }
            const float t = turns - roundEven(turns);
            float sine, cosine;
            if (pc.fastTrig != 0)
                SinCosTurnsFast(t, sine, cosine);
            else
                SinCosTurnsAccurate(t, sine, cosine);
            re += amplitude * cosine;
            im += amplitude * sine;
        }
    }
    if (inside) wrp[plane * pc.planeStride + uint(j * pc.gridWidth + i)] = vec2(re, im);
    barrier();  // tileFragments was cleared before any thread adds to it
    if (inside && count != 0u) atomicAdd(tileFragments, count);
    barrier();
    if (lx == 0 && ly == 0) fragments[plane * uint(pc.tileCount) + tile] = tileFragments;
}
