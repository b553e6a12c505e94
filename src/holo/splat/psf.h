// Per-point, per-row and per-fragment maths of point-based CGH splatting: one point's
// diverging spherical wave on the WRP (paper Eq. 5-6, DESIGN.md "The optics in formulas"),
// its 16 angular segments (paper 3.4, DESIGN.md "Occlusion") and the two sine/cosine
// flavours (paper 3.4). Plain inline functions over plain structs, no virtual calls and no
// allocation, so that the CPU tile kernel (tile.h) uses them per point and per disk row (or
// mirrors them in SIMD lanes) and a later GPU backend can use them per point and per fragment.
//
// Units: everything here is in pixels of the plane grid (lengths divided by the pitch p) and
// in turns (phase / 2 pi). Working in turns makes range reduction t - round(t), exact in
// floating point.
//
// Phase without cancellation (DESIGN.md): k R = k d' + k (R - d'). The constant
// (k d' + phi) / 2 pi is reduced in double once per point (`baseTurns`); the rest,
//   (R - d') / lambda = (d' / lambda) (sqrt(1 + u) - 1),   u = rho^2 / d'^2 <= (r tan theta_max)^2,
// is small (tens of turns at most) and evaluated either exactly, as rho^2 / (lambda (R + d')),
// or, when that is cheaper and accurate enough, as a short polynomial in s = rho^2 / p^2 whose
// coefficients are fitted per point (`PrepareDisk`).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "holo/core/points.h"
#include "holo/splat/disk_math.h"
#include "holo/splat/fragment_math.h"

namespace holo {

// Disk segments, the phase and amplitude series' bounds, the structs DiskOptics, DiskRow,
// DiskCoverage and PreparedDisk and the per-point functions (DiskRowOf, CoverDisk,
// PhaseSeries, PrepareDiskAt): disk_math.h, which the Vulkan preparation shader includes too.

// ---------------------------------------------------------------------------------------
// Sine and cosine of 2 pi t for t in [-1/2, 1/2] (turns, already reduced).

// SinCosTurnsAccurate, SinCosTurnsFast and their coefficients: fragment_math.h, which the
// Vulkan shaders include too.

// ---------------------------------------------------------------------------------------
// Segments.

// cot(s pi / 8), s = 0..8, the segment boundaries as slopes; exact 0 and +-1 where they are.
inline constexpr double kSegmentCot[9] = {HUGE_VAL, kCotEighthPi,        kCotQuarterPi, kCotThreeEighthsPi,
                                          0.0,      -kCotThreeEighthsPi, -kCotQuarterPi, -kCotEighthPi,
                                          -HUGE_VAL};

// Segment of a hologram-space offset (dx right, dyUp up, any unit) from a point's centre,
// by comparisons with the boundary lines (what the tile kernel does per row), no atan2.
HOLO_HOST_DEVICE inline int SegmentOfOffset(double dx, double dyUp) {
    if (dyUp == 0.0) return dx >= 0.0 ? 0 : kDiskSegments / 2;
    int s = 0;
    if (dyUp > 0.0) {  // upper half: the angle grows as dx decreases; boundary k at dx = dyUp cot
        for (int k = 1; k < 8; ++k) s += dx <= dyUp * kSegmentCot[k];
        return s;
    }
    for (int k = 1; k < 8; ++k) s += dx >= dyUp * kSegmentCot[k];  // lower half: grows with dx
    return 8 + s;
}

// ---------------------------------------------------------------------------------------
// One point, prepared for splatting onto a plane grid.

HOLO_HOST_DEVICE inline DiskOptics MakeDiskOptics(double wavelength, double pitch, double radiusScale,
                                                  bool inverseR, bool allowSeries = true,
                                                  bool energyAmplitude = false) {
    DiskOptics o;
    o.wavelength = wavelength;
    o.pitch = pitch;
    o.radiusScale = radiusScale;
    const double sinThetaMax = wavelength / (2.0 * pitch);
    o.tanThetaMax = sinThetaMax / std::sqrt(1.0 - sinThetaMax * sinThetaMax);
    o.inverseR = inverseR;
    o.allowSeries = allowSeries;
    o.energyAmplitude = energyAmplitude;
    return o;
}

// Prepares point (x, y) in metres (hologram space) on `grid` (disk_math.h PrepareDiskAt: the
// signed depth, diverging and converging waves, the energy rule). The grid's pitch must be the
// optics' pitch.
HOLO_HOST_DEVICE inline PreparedDisk PrepareDisk(const DiskOptics& optics, const PlaneGeometry& grid,
                                                 double x, double y, double signedDepth, float amplitude,
                                                 float phase, uint16_t segmentMask = kAllSegments) {
    return PrepareDiskAt(optics, grid.ColumnOf(x), grid.RowOf(y), signedDepth, amplitude, phase, segmentMask);
}

// Calls visit(tile) for each tile of tileWidth x tileHeight pixels (tilesX of them a row)
// holding a pixel of the disk's bounding box whose nearest pixel is within the disk; none for a
// disk with no visible segment. The binning of the CPU's tile kernel and of the Vulkan splat
// (whose preparation shader runs the same PixelRange and DiskReachesTile).
template <class Visit>
void ForEachDiskTile(const PreparedDisk& disk, int gridWidth, int gridHeight, int tileWidth, int tileHeight,
                     int tilesX, Visit&& visit) {
    if (disk.segmentMask == 0) return;
    int i0, i1, j0, j1;
    if (!PixelRange(disk.column, disk.radius, gridWidth, i0, i1)) return;
    if (!PixelRange(disk.row, disk.radius, gridHeight, j0, j1)) return;
    for (int ty = j0 / tileHeight; ty <= j1 / tileHeight; ++ty) {
        const int rowLo = ty * tileHeight, rowHi = std::min(gridHeight, rowLo + tileHeight) - 1;
        for (int tx = i0 / tileWidth; tx <= i1 / tileWidth; ++tx) {
            const int colLo = tx * tileWidth, colHi = std::min(gridWidth, colLo + tileWidth) - 1;
            if (DiskReachesTile(disk.column, disk.row, disk.radiusSquared, colLo, colHi, rowLo, rowHi))
                visit(ty * tilesX + tx);
        }
    }
}

// ---------------------------------------------------------------------------------------
// One row of a disk.

// x - round(x) for |x| < 2^62, in [-1/2, 1/2], by truncation (baseline x86-64 has no
// rounding instruction; this stays branch-free).
HOLO_HOST_DEVICE HOLO_ROW_INLINE double ReduceTurns(double x) {
    double r = x - double(int64_t(x));
    r -= double(r > 0.5);
    r += double(r < -0.5);
    return r;
}

// Columns of row j inside the disk: (i - column)^2 + (j - row)^2 <= radius^2.
HOLO_HOST_DEVICE HOLO_ROW_INLINE DiskRow DiskRowAt(const PreparedDisk& disk, int j) {
    return DiskRowOf(disk.column, disk.row, disk.radiusSquared, j);
}

// Float constants of one row for the vector loop, as functions of q = dx^2 (dx = i - column):
// turns(q) = sum_m phase[m] q^m (phase[0] reduced to [-1/2, 1/2)), amplitude likewise.
// Exact form: turns = phase[0] + pitchTurns s / (sqrt(s + depth^2) + depth), s = q + dySquared.
struct RowConstants {
    float phase[kMaxPhaseTerms + 1] = {};
    float amplitude[kAmplitudeTerms] = {};
    float dySquared = 0.0f;
    float depthPixels = 0.0f, depthSquared = 0.0f;
    float pitchTurns = 0.0f;
};

// Expands the per-point series in s = q + dy^2 into a series in q for one row (binomial
// theorem), in double, then rounds to float: the row-constant part is hoisted out of the loop.
// `terms`: disk.phaseTerms, or a compile-time bound on it (at least 1) from a caller that is
// specialised on it; coefficients past phaseTerms are zero.
HOLO_HOST_DEVICE HOLO_ROW_INLINE RowConstants RowConstantsAt(const PreparedDisk& disk, double dyUp,
                                                             int terms) {
    RowConstants c;
    const double dy2 = dyUp * dyUp;
    c.dySquared = float(dy2);
    c.depthPixels = float(disk.depthPixels);
    c.depthSquared = float(disk.depthPixels * disk.depthPixels);
    c.pitchTurns = float(disk.pitchTurns);
    if (terms == kExactPhase) {
        c.phase[0] = float(ReduceTurns(disk.baseTurns));
        c.amplitude[0] = float(disk.amplitude[0]);
        return c;
    }
    // P(q + dy2) as a polynomial in q: the Taylor shift by repeated synthetic division
    // (no divisions, O(terms^2) multiply-adds), in double.
    double shifted[kMaxPhaseTerms + 1];
    shifted[0] = disk.baseTurns;
    for (int n = 1; n <= terms; ++n) shifted[n] = disk.phase[n - 1];
    for (int k = 0; k < terms; ++k)
        for (int n = terms - 1; n >= k; --n) shifted[n] += dy2 * shifted[n + 1];
    shifted[0] = ReduceTurns(shifted[0]);
    for (int m = 0; m <= terms; ++m) c.phase[m] = float(shifted[m]);
    if (disk.inverseR) {
        double amplitude[kAmplitudeTerms];
        for (int n = 0; n < kAmplitudeTerms; ++n) amplitude[n] = disk.amplitude[n];
        for (int k = 0; k < kAmplitudeTerms - 1; ++k)
            for (int n = kAmplitudeTerms - 2; n >= k; --n) amplitude[n] += dy2 * amplitude[n + 1];
        for (int m = 0; m < kAmplitudeTerms; ++m) c.amplitude[m] = float(amplitude[m]);
    } else {
        c.amplitude[0] = float(disk.amplitude[0]);
    }
    return c;
}

HOLO_HOST_DEVICE HOLO_ROW_INLINE RowConstants RowConstantsAt(const PreparedDisk& disk, double dyUp) {
    return RowConstantsAt(disk, dyUp, disk.phaseTerms);
}

struct ColumnRun {
    int begin, end;
};

// Splits the columns [begin, end) of a disk row into runs of visible segments, in increasing
// column order; returns the number of runs (at most 8). Along a row the polar angle is
// monotonic, so each segment is one interval of columns bounded where the row meets the
// segment's boundary lines (dx = dyUp cot(s pi / 8)), with the half-open [s, s+1) convention.
HOLO_HOST_DEVICE inline int VisibleRunsMasked(const PreparedDisk& disk, double dyUp, int begin, int end,
                                              ColumnRun* runs);

HOLO_HOST_DEVICE HOLO_ROW_INLINE int VisibleRuns(const PreparedDisk& disk, double dyUp, int begin, int end,
                                                 ColumnRun* runs) {
    if (begin >= end) return 0;
    const uint16_t mask = disk.segmentMask;
    if (mask == kAllSegments || (dyUp > 0.0 && (mask & 0x00FF) == 0x00FF) ||
        (dyUp < 0.0 && (mask & 0xFF00) == 0xFF00)) {
        runs[0] = {begin, end};
        return 1;
    }
    return VisibleRunsMasked(disk, dyUp, begin, end, runs);
}

// The general case of VisibleRuns (some segments of this half of the disk hidden).
HOLO_HOST_DEVICE inline int VisibleRunsMasked(const PreparedDisk& disk, double dyUp, int begin, int end,
                                              ColumnRun* runs) {
    const uint16_t mask = disk.segmentMask;
    // Column where segment boundary k starts: clamped to [begin, end] before conversion.
    auto clampColumn = [&](double c) { return int(std::min(double(end), std::max(double(begin), c))); };
    int count = 0;
    auto emit = [&](int segment, int from, int to) {
        if (from >= to || !((mask >> segment) & 1)) return;
        if (count > 0 && runs[count - 1].end == from)
            runs[count - 1].end = to;
        else
            runs[count++] = {from, to};
    };
    if (dyUp == 0.0) {  // dx < 0: angle pi (segment 8); dx >= 0: angle 0 (segment 0)
        const int split = clampColumn(std::ceil(disk.column));
        emit(8, begin, split);
        emit(0, split, end);
        return count;
    }
    if (dyUp > 0.0) {
        // Segment s has dyUp cot((s+1) pi/8) < dx <= dyUp cot(s pi/8); columns increase from s = 7 to 0.
        int from = begin;
        for (int s = 7; s >= 0; --s) {
            const int to = s == 0 ? end : clampColumn(std::floor(disk.column + dyUp * kSegmentCot[s]) + 1.0);
            emit(s, from, to);
            from = std::max(from, to);
        }
        return count;
    }
    // Segment 8 + k has dyUp cot(k pi/8) <= dx < dyUp cot((k+1) pi/8); columns increase with k.
    int from = begin;
    for (int k = 0; k < 8; ++k) {
        const int to = k == 7 ? end : clampColumn(std::ceil(disk.column + dyUp * kSegmentCot[k + 1]));
        emit(8 + k, from, to);
        from = std::max(from, to);
    }
    return count;
}

// Scalar value of one fragment (what a GPU fragment shader would compute), for tests and as
// the definition the vector kernel follows: the complex contribution of `disk` at grid
// offset (dx, dy) = (i - column, j - row) pixels, inside the disk.
HOLO_HOST_DEVICE inline void FragmentValue(const PreparedDisk& disk, const RowConstants& row, float dx,
                                           bool fastTrig, float& re, float& im) {
    const float q = dx * dx;
    float turns, amplitude;
    if (disk.phaseTerms == kExactPhase) {
        const float s = q + row.dySquared;
        const float radius = std::sqrt(s + row.depthSquared);
        turns = row.phase[0] + row.pitchTurns * s / (radius + row.depthPixels);
        amplitude = disk.inverseR ? row.amplitude[0] / std::max(radius, 0.5f) : row.amplitude[0];
    } else {
        turns = row.phase[kMaxPhaseTerms];
        for (int m = kMaxPhaseTerms - 1; m >= 0; --m) turns = std::fma(turns, q, row.phase[m]);
        amplitude = row.amplitude[kAmplitudeTerms - 1];
        for (int m = kAmplitudeTerms - 2; m >= 0; --m) amplitude = std::fma(amplitude, q, row.amplitude[m]);
    }
    const float t = turns - std::nearbyint(turns);
    float s, c;
    if (fastTrig)
        SinCosTurnsFast(t, s, c);
    else
        SinCosTurnsAccurate(t, s, c);
    re = amplitude * c;
    im = amplitude * s;
}

}  // namespace holo
