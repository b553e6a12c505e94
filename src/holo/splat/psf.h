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

#ifndef HOLO_HOST_DEVICE
#if defined(__CUDACC__) || defined(__HIPCC__)
#define HOLO_HOST_DEVICE __host__ __device__
#else
#define HOLO_HOST_DEVICE
#endif
#endif

#include "holo/splat/fragment_math.h"

// Per-row helpers are forced inline: called once per disk row from code compiled for AVX-512
// etc. (tile.cpp), an out-of-line copy would be compiled for baseline x86-64, where for
// instance std::round is a libm call (measured: 30% slower).
#if defined(__CUDACC__) || defined(__HIPCC__)
#define HOLO_ROW_INLINE __forceinline__
#elif defined(__GNUC__)
#define HOLO_ROW_INLINE inline __attribute__((always_inline))
#else
#define HOLO_ROW_INLINE inline
#endif

namespace holo {

// Paper 3.4: each disk is split into 16 angular segments. Segment s covers the polar angle
// [s, s + 1) * 2 pi / 16 of the offset from the point's centre, counter-clockwise from +x in
// hologram space (y up). The centre itself (zero offset) belongs to segment 0.
inline constexpr int kDiskSegments = 16;
inline constexpr uint16_t kAllSegments = 0xFFFF;

// Phase series: at most this many powers of s; beyond, or when u_max >= 1/2, the exact form.
inline constexpr int kMaxPhaseTerms = 4;
inline constexpr int kExactPhase = -1;
// Largest phase error the series may add (radians), bound proven per point in PrepareDisk.
// A quarter of the 1e-4 rad budget, so that float rounding in the kernel keeps room; with
// economised series it gives 2 terms for every point at r = 1 (depths <= 9 mm, 450-638 nm).
inline constexpr double kPhaseSeriesTolerance = 2.5e-5;
// 1/R as a series in s (inverseR): kept to s^(kAmplitudeTerms - 1), relative error bound.
inline constexpr int kAmplitudeTerms = 4;
inline constexpr double kAmplitudeSeriesTolerance = 1e-6;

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

struct DiskOptics {
    double wavelength = 0.0;   // metres
    double pitch = 0.0;        // metres
    double radiusScale = 1.0;  // r of Eq. 5
    double tanThetaMax = 0.0;  // grating equation, sin(theta_max) = lambda / (2 p)
    bool inverseR = false;     // multiply the wave by 1 / R
    bool allowSeries = true;   // false: always the exact form (for benchmarks and tests)
    // DESIGN.md "Colour and amplitude": true (hologram.amplitude = "energy"), a point of
    // amplitude a puts energy a^2 on the plane, spread over the pixel centres its disk covers
    // (DiskPixelAmplitude); false ("paper"), every covered pixel receives a itself.
    bool energyAmplitude = false;
};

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

struct DiskRow {
    int begin = 0, end = 0;  // grid columns [begin, end) with rho <= rho_max (end <= begin: none)
    double dyUp = 0.0;       // hologram-space offset of the row from the centre, pixels (y up)
};

// floor and ceil to an integer by truncation, exact for |x| < 2^63: on baseline x86-64 (no
// SSE4.1 rounding instruction) std::floor and std::ceil are libm calls, and CoverDisk makes
// two per disk row for every point it prepares.
HOLO_HOST_DEVICE HOLO_ROW_INLINE int64_t FloorToInt(double x) {
    const int64_t t = int64_t(x);
    return t - int64_t(double(t) > x);
}
HOLO_HOST_DEVICE HOLO_ROW_INLINE int64_t CeilToInt(double x) {
    const int64_t t = int64_t(x);
    return t + int64_t(double(t) < x);
}

// Columns of row j inside the disk centred at (column, row): (i - column)^2 + (j - row)^2 <=
// radiusSquared. The one definition of which pixels a disk covers.
HOLO_HOST_DEVICE HOLO_ROW_INLINE DiskRow DiskRowOf(double column, double row, double radiusSquared, int j) {
    DiskRow r;
    r.dyUp = row - j;
    const double rest = radiusSquared - r.dyUp * r.dyUp;
    if (rest < 0.0) return r;
    const double halfWidth = std::sqrt(rest);
    r.begin = int(CeilToInt(column - halfWidth));
    r.end = int(FloorToInt(column + halfWidth)) + 1;
    return r;
}

// ---------------------------------------------------------------------------------------
// Energy of a disk (DESIGN.md "Colour and amplitude").

// What the pixel centres a disk covers add up to: their number, and the sum of 1 / R^2 over
// them (R in pixels, clamped to R >= 1/2 as the kernel clamps it), on the unbounded grid (the
// disk's energy does not depend on where the plane's edges cut it).
struct DiskCoverage {
    double pixels = 0.0;
    double inverseR2 = 0.0;
};

// Rows j with (row - j)^2 <= radiusSquared, and in each the columns of DiskRowAt: the same
// expressions, so that the count is exactly the set of pixels the kernel writes. The 1 / R^2
// sum is exact for small disks; above kExactInverseR2Pixels pixels it is the disk's mean,
// ln(1 + rho_max^2 / d'^2) / rho_max^2 per pixel (R varies by under 0.3% across a disk at
// r tan(theta_max) <= 0.08, so the mean differs from the lattice sum by far less than float
// rounding of the amplitude).
inline constexpr double kExactInverseR2Pixels = 1024.0;

// Sum of end - begin over the rows j0..j1 of DiskRowOf that hold pixels: the pixel count of
// CoverDisk. The scalar form is the definition; on the CPU CountDiskPixels (cover.cpp) gives the
// same count from the same expressions in SIMD lanes.
HOLO_HOST_DEVICE inline double CountDiskPixelsScalar(double column, double row, double radiusSquared, int j0,
                                                     int j1) {
    double pixels = 0.0;
    for (int j = j0; j <= j1; ++j) {
        const DiskRow r = DiskRowOf(column, row, radiusSquared, j);
        if (r.end > r.begin) pixels += double(r.end - r.begin);
    }
    return pixels;
}
#if !defined(__CUDACC__) && !defined(__HIPCC__)
double CountDiskPixels(double column, double row, double radiusSquared, int j0, int j1);
#endif

HOLO_HOST_DEVICE inline DiskCoverage CoverDisk(double column, double row, double radiusSquared, double depthPixels,
                                               bool inverseR) {
    DiskCoverage cover;
    if (!(radiusSquared >= 0.0)) return cover;
    const double radius = std::sqrt(radiusSquared);
    const double depth2 = depthPixels * depthPixels;
    const int j0 = int(FloorToInt(row - radius)) - 1, j1 = int(CeilToInt(row + radius)) + 1;
#if defined(__CUDACC__) || defined(__HIPCC__)
    cover.pixels = CountDiskPixelsScalar(column, row, radiusSquared, j0, j1);
#else
    cover.pixels = CountDiskPixels(column, row, radiusSquared, j0, j1);
#endif
    if (!inverseR) return cover;
    if (cover.pixels > kExactInverseR2Pixels && radiusSquared > 0.0) {
        cover.inverseR2 = cover.pixels * std::log1p(radiusSquared / depth2) / radiusSquared;
        return cover;
    }
    for (int j = j0; j <= j1; ++j) {
        const DiskRow r = DiskRowOf(column, row, radiusSquared, j);
        for (int i = r.begin; i < r.end; ++i) {
            const double dx = i - column;
            cover.inverseR2 += 1.0 / std::max(dx * dx + r.dyUp * r.dyUp + depth2, 0.25);
        }
    }
    return cover;
}

// The factor on a point's amplitude a that makes the disk's energy a^2 under the energy rule:
// every covered pixel gets a / sqrt(N), or with 1/R, a / (sqrt(sum 1/R^2) R), R in pixels. In
// the kernel's units (1/R is applied in metres, a / R_metres) the 1/R factor carries the pitch.
HOLO_HOST_DEVICE inline double DiskEnergyScale(const DiskCoverage& cover, bool inverseR, double pitch) {
    if (inverseR) return cover.inverseR2 > 0.0 ? pitch / std::sqrt(cover.inverseR2) : 0.0;
    return cover.pixels > 0.0 ? 1.0 / std::sqrt(cover.pixels) : 0.0;
}

struct PreparedDisk {
    double column = 0.0, row = 0.0;  // centre on the grid, fractional pixel indices
    double radius = 0.0;             // Eq. 5: rho_max / p
    double radiusSquared = 0.0;
    double baseTurns = 0.0;    // (k d' + phi) / 2 pi reduced to [0, 1), in double
    double depthPixels = 0.0;  // d' / p
    double pitchTurns = 0.0;   // p / lambda: turns per pixel of path difference (exact form)
    // Series form: turns above baseTurns = sum_n phase[n] s^(n+1), s = rho^2 / p^2; the
    // series' constant term is folded into baseTurns and kept here too (for tests).
    double phase[kMaxPhaseTerms] = {};
    double seriesOffsetTurns = 0.0;
    // Amplitude: without inverseR amplitude[0] = a. With it, series form: a / R =
    // sum_n amplitude[n] s^n (1/m); exact form: amplitude[0] = a / p, divided by max(R/p, 1/2).
    double amplitude[kAmplitudeTerms] = {};
    int phaseTerms = 0;  // 0..kMaxPhaseTerms, or kExactPhase
    bool inverseR = false;
    uint16_t segmentMask = kAllSegments;
};

// binom(1/2, n): sqrt(1 + u) = sum_n binom(1/2, n) u^n = 1 + u/2 - u^2/8 + u^3/16 - 5u^4/128 ...
HOLO_HOST_DEVICE inline double SqrtSeriesCoefficient(int n) {
    double c = 1.0;
    for (int k = 0; k < n; ++k) c *= (0.5 - k) / (k + 1);
    return c;
}

// Bound (turns) on the error of the degree-n economised series of D (sqrt(1 + u) - 1) on
// [0, uMax] (see PhaseSeries): removing the u^(n+1) term with a shifted Chebyshev polynomial
// costs |a_(n+1)| uMax^(n+1) / 2^(2n+1); the Taylor tail beyond u^(n+1) alternates with
// decreasing terms for u < 1, so it is at most |a_(n+2)| uMax^(n+2). n = 0: the constant 0.
HOLO_HOST_DEVICE inline double PhaseSeriesError(int n, double turnsScale, double uMax) {
    if (n == 0) return turnsScale * 0.5 * uMax;
    const double next = std::fabs(SqrtSeriesCoefficient(n + 1)) * std::pow(uMax, n + 1);
    const double tail = std::fabs(SqrtSeriesCoefficient(n + 2)) * std::pow(uMax, n + 2);
    return turnsScale * (next / std::ldexp(1.0, 2 * n + 1) + tail);
}

// Fewest terms whose bound is within toleranceTurns; kExactPhase when none up to
// kMaxPhaseTerms is (or uMax >= 1/2, where the series converges slowly).
HOLO_HOST_DEVICE inline int PhaseSeriesTerms(double turnsScale, double uMax, double toleranceTurns) {
    if (!(uMax < 0.5)) return kExactPhase;
    for (int n = 0; n <= kMaxPhaseTerms; ++n)
        if (PhaseSeriesError(n, turnsScale, uMax) <= toleranceTurns) return n;
    return kExactPhase;
}

// The degree-`terms` polynomial for D (sqrt(1 + s / depth^2) - 1) on s in [0, sMax]
// (s = rho^2 / p^2, sMax = radius^2): Taylor to degree terms + 1, then the top term traded
// for the shifted Chebyshev polynomial T*_(terms+1)(s / sMax) (Chebyshev economisation: a
// near-minimax fit, about 2^(2 terms + 1) times more accurate than the truncated Taylor
// series, so that typically 2 terms do instead of 3). Writes coefficients[n - 1] of s^n,
// n = 1..terms, and returns the constant term (turns, to be added to the base phase).
HOLO_HOST_DEVICE inline double PhaseSeries(int terms, double turnsScale, double uMax, double sMax,
                                           double* coefficients) {
    if (terms == 0) return 0.0;
    // In x = s / sMax: g_n = D a_n uMax^n.
    double g[kMaxPhaseTerms + 2] = {};
    for (int n = 1; n <= terms + 1; ++n) g[n] = turnsScale * SqrtSeriesCoefficient(n) * std::pow(uMax, n);
    // Coefficients of T*_m(x) = T_m(2x - 1): T*_0 = 1, T*_1 = 2x - 1, T*_(m+1) = 2 (2x - 1) T*_m - T*_(m-1).
    double previous[kMaxPhaseTerms + 2] = {1.0}, current[kMaxPhaseTerms + 2] = {-1.0, 2.0};
    for (int m = 1; m < terms + 1; ++m) {
        double next[kMaxPhaseTerms + 2] = {};
        for (int k = 0; k <= m; ++k) {
            next[k + 1] += 4.0 * current[k];
            next[k] -= 2.0 * current[k];
        }
        for (int k = 0; k <= m + 1; ++k) next[k] -= previous[k];
        for (int k = 0; k < kMaxPhaseTerms + 2; ++k) {
            previous[k] = current[k];
            current[k] = next[k];
        }
    }
    // Subtract g_(n+1) T*_(n+1) / 2^(2n+1): cancels x^(n+1), changes x^0..x^n.
    const double scale = g[terms + 1] / std::ldexp(1.0, 2 * terms + 1);
    for (int k = 0; k <= terms; ++k) g[k] -= scale * current[k];
    double power = 1.0;
    for (int n = 1; n <= terms; ++n) {
        power *= sMax;
        coefficients[n - 1] = g[n] / power;
    }
    return g[0];
}

// The segment mask as the recording plane sees it: a point beyond its plane (converging wave)
// sends the light that leaves it towards polar angle phi through the plane offset at phi + pi,
// so the plane's segment s carries the point's segment s + 8 (mod 16).
HOLO_HOST_DEVICE inline uint16_t ConvergingSegmentMask(uint16_t mask) {
    return uint16_t((mask >> (kDiskSegments / 2)) | (mask << (kDiskSegments / 2)));
}

// Prepares point (x, y) in metres (hologram space), amplitude a and phase phi (rad), at signed
// distance `depth` from the recording plane (DESIGN.md "Propagation"): depth >= 0, the plane lies
// between the point and the viewer and records a diverging wave a exp(j (k R + phi)); depth < 0,
// the point lies beyond the plane (farther from the SLM) and the plane records the wave that
// converges onto it, a exp(j (pi + phi - k R)). The factor exp(j pi) is the focus's phase
// anomaly: a converging spherical wave comes out of its focus with its phase advanced by pi, so
// both forms propagate to the same field on the SLM (tested in pointfield_test.cpp against
// the paper's plane). The disk radius uses |depth|. The grid's pitch must be the optics' pitch.
HOLO_HOST_DEVICE inline PreparedDisk PrepareDisk(const DiskOptics& optics, const PlaneGeometry& grid,
                                                 double x, double y, double signedDepth, float amplitude,
                                                 float phase, uint16_t segmentMask = kAllSegments) {
    constexpr double kTwoPi = 6.283185307179586477;
    const bool converging = signedDepth < 0.0;
    const double depth = converging ? -signedDepth : signedDepth;
    if (converging) segmentMask = ConvergingSegmentMask(segmentMask);
    PreparedDisk disk;
    disk.column = grid.ColumnOf(x);
    disk.row = grid.RowOf(y);
    disk.depthPixels = depth / optics.pitch;
    disk.radius = optics.radiusScale * disk.depthPixels * optics.tanThetaMax;  // Eq. 5
    disk.radiusSquared = disk.radius * disk.radius;
    disk.pitchTurns = optics.pitch / optics.wavelength;
    disk.inverseR = optics.inverseR;
    disk.segmentMask = segmentMask;

    bool widened = false;
    if (optics.energyAmplitude) {
        DiskCoverage cover =
            CoverDisk(disk.column, disk.row, disk.radiusSquared, disk.depthPixels, optics.inverseR);
        if (cover.pixels == 0.0) {
            // DESIGN.md: a disk that covers no pixel centre gives its energy to the nearest pixel.
            // The disk grows to reach it (a hair beyond, so that rounding cannot miss it); ties
            // share it.
            const double dx = std::nearbyint(disk.column) - disk.column, dy = std::nearbyint(disk.row) - disk.row;
            disk.radiusSquared = (dx * dx + dy * dy) * (1.0 + 1e-9) + 1e-12;
            disk.radius = std::sqrt(disk.radiusSquared);
            cover = CoverDisk(disk.column, disk.row, disk.radiusSquared, disk.depthPixels, optics.inverseR);
            widened = true;
        }
        amplitude = float(double(amplitude) * DiskEnergyScale(cover, optics.inverseR, optics.pitch));
    }

    const double turnsScale = depth / optics.wavelength;  // D = d' / lambda
    const double rt = optics.radiusScale * optics.tanThetaMax;
    const double uMax = rt * rt;
    // A widened disk reaches beyond u_max, where the series was not fitted: exact form.
    int terms = optics.allowSeries && !widened ? PhaseSeriesTerms(turnsScale, uMax, kPhaseSeriesTolerance / kTwoPi)
                                               : kExactPhase;
    // 1/R by series (1 + u)^(-1/2) = 1 - u/2 + 3u^2/8 - 5u^3/16 + ... (alternating, decreasing):
    // only where R >= p/2 holds on the whole disk (d' >= p/2) and kAmplitudeTerms suffice.
    if (optics.inverseR && terms != kExactPhase) {
        const double tail = 35.0 / 128.0 * uMax * uMax * uMax * uMax;  // first term left out
        if (disk.depthPixels < 0.5 || !(tail <= kAmplitudeSeriesTolerance)) terms = kExactPhase;
    }
    disk.phaseTerms = terms;
    // (k d' + phi) mod 2 pi, in turns, once per point in double (plus the series' constant).
    disk.seriesOffsetTurns =
        terms == kExactPhase ? 0.0 : PhaseSeries(terms, turnsScale, uMax, disk.radiusSquared, disk.phase);
    double base = depth / optics.wavelength + double(phase) / kTwoPi + disk.seriesOffsetTurns;
    if (converging) {
        // pi + phi - k R: every term of k R changes sign (series coefficients, the exact form's
        // turns per pixel), the half turn is added once.
        base = 0.5 + double(phase) / kTwoPi - depth / optics.wavelength - disk.seriesOffsetTurns;
        disk.seriesOffsetTurns = -disk.seriesOffsetTurns;
        disk.pitchTurns = -disk.pitchTurns;
        for (double& c : disk.phase) c = -c;
    }
    disk.baseTurns = base - std::floor(base);
    if (terms == kExactPhase) {
        disk.amplitude[0] = optics.inverseR ? double(amplitude) / optics.pitch : double(amplitude);
        return disk;
    }
    const double inverseDepth2 = optics.inverseR ? 1.0 / (disk.depthPixels * disk.depthPixels) : 0.0;
    if (optics.inverseR) {
        double g = double(amplitude) / depth;  // a / d' times binom(-1/2, n) / (d'/p)^(2n)
        for (int n = 0; n < kAmplitudeTerms; ++n) {
            disk.amplitude[n] = g;
            g *= (-0.5 - n) / (n + 1) * inverseDepth2;
        }
    } else {
        disk.amplitude[0] = amplitude;
    }
    return disk;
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
