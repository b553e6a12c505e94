// The per-point maths of splatting in the common subset of C++20 and GLSL 4.50 (with
// GL_EXT_shader_explicit_arithmetic_types_int64): which pixels a disk covers, its energy
// (DESIGN.md "Colour and amplitude"), the fitted phase series and the prepared disk itself
// (PrepareDiskAt: centre, radius, base phase, series, amplitude terms), and which 16 x 16 tiles
// it reaches. psf.h (the CPU's tile kernel and the Vulkan backend's host preparation) and the
// Vulkan preparation shader (gpu/shaders/prepare.comp) include this one file, so that both
// prepare every point by the same double arithmetic.
//
// The macros give each language its spelling (fragment_math.h explains the idea): in C++ the
// library calls are std::'s, so the CPU's bits are what psf.h computed before this file
// existed; GLSL has no double pow, log1p or nearbyint, so integer powers are repeated
// products (a few ulps from std::pow), log1p is a series and nearbyint is roundEven. Every
// literal is exact in float (GLSL reads an unsuffixed literal as float) or given by its bits.
#ifndef HOLO_SPLAT_DISK_MATH_H
#define HOLO_SPLAT_DISK_MATH_H

#ifdef __cplusplus
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "holo/splat/fragment_math.h"  // HOLO_HOST_DEVICE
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
#define HOLO_DISK_FN HOLO_HOST_DEVICE inline
#define HOLO_DISK_ROW_FN HOLO_HOST_DEVICE HOLO_ROW_INLINE
#define HOLO_DISK_CONST inline constexpr
#define HOLO_DISK_INIT(value) = value
#define HOLO_DISK_IN(type) const type&
#define HOLO_DISK_INOUT(type) type&
#define HOLO_DISK_MASK uint16_t
#define HOLO_DISK_SQRT(x) std::sqrt(x)
#define HOLO_DISK_FLOOR(x) std::floor(x)
#define HOLO_DISK_CEIL(x) std::ceil(x)
#define HOLO_DISK_ABS(x) std::fabs(x)
#define HOLO_DISK_NEAREST(x) std::nearbyint(x)
#define HOLO_DISK_POWN(x, n) std::pow(x, n)
#define HOLO_DISK_LDEXP(x, n) std::ldexp(x, n)
#define HOLO_DISK_LOG1P(x) std::log1p(x)
#define HOLO_DISK_MAX(a, b) std::max(a, b)
#define HOLO_DISK_MIN(a, b) std::min(a, b)
namespace holo {
#else
#define HOLO_DISK_FN
#define HOLO_DISK_ROW_FN
#define HOLO_DISK_CONST const
#define HOLO_DISK_INIT(value)
#define HOLO_DISK_IN(type) in type
#define HOLO_DISK_INOUT(type) inout type
#define HOLO_DISK_MASK uint
#define HOLO_DISK_SQRT(x) sqrt(x)
#define HOLO_DISK_FLOOR(x) floor(x)
#define HOLO_DISK_CEIL(x) ceil(x)
#define HOLO_DISK_ABS(x) abs(x)
#define HOLO_DISK_NEAREST(x) roundEven(x)
#define HOLO_DISK_POWN(x, n) DiskPowN(x, n)
#define HOLO_DISK_LDEXP(x, n) ldexp(double(x), n)
#define HOLO_DISK_LOG1P(x) DiskLog1p(x)
#define HOLO_DISK_MAX(a, b) max(a, b)
#define HOLO_DISK_MIN(a, b) min(a, b)
#define HOLO_DISK_F64(high, low) packDouble2x32(uvec2(low, high))
#endif

// Paper 3.4: each disk is split into 16 angular segments. Segment s covers the polar angle
// [s, s + 1) * 2 pi / 16 of the offset from the point's centre, counter-clockwise from +x in
// hologram space (y up). The centre itself (zero offset) belongs to segment 0.
HOLO_DISK_CONST int kDiskSegments = 16;
// Phase series: at most this many powers of s; beyond, or when u_max >= 1/2, the exact form.
HOLO_DISK_CONST int kMaxPhaseTerms = 4;
HOLO_DISK_CONST int kExactPhase = -1;
// 1/R as a series in s (inverseR): kept to s^(kAmplitudeTerms - 1), relative error bound.
HOLO_DISK_CONST int kAmplitudeTerms = 4;
// CoverDisk: the 1 / R^2 sum is exact up to this many pixels, the disk's mean beyond.
HOLO_DISK_CONST double kExactInverseR2Pixels = 1024.0;
#ifdef __cplusplus
inline constexpr uint16_t kAllSegments = 0xFFFF;
inline constexpr double kDiskTwoPi = 6.283185307179586477;
// Largest phase error the series may add (radians), bound proven per point in PrepareDisk.
// A quarter of the 1e-4 rad budget, so that float rounding in the kernel keeps room; with
// economised series it gives 2 terms for every point at r = 1 (depths <= 9 mm, 450-638 nm).
inline constexpr double kPhaseSeriesTolerance = 2.5e-5;
inline constexpr double kAmplitudeSeriesTolerance = 1e-6;
// A widened disk's radius: a hair beyond its nearest pixel centre (PrepareDiskAt).
inline constexpr double kWidenFactor = 1.0 + 1e-9;
inline constexpr double kWidenTerm = 1e-12;
#else
const uint kAllSegments = 0xFFFFu;
#define kDiskTwoPi HOLO_DISK_F64(0x401921fbu, 0x54442d18u)
#define kPhaseSeriesTolerance HOLO_DISK_F64(0x3efa36e2u, 0xeb1c432du)
#define kAmplitudeSeriesTolerance HOLO_DISK_F64(0x3eb0c6f7u, 0xa0b5ed8du)
#define kWidenFactor (1.0LF + HOLO_DISK_F64(0x3e112e0bu, 0xe826d695u))
#define kWidenTerm HOLO_DISK_F64(0x3d719799u, 0x812dea11u)

// x^n, n >= 0, by repeated products (GLSL has no double pow).
double DiskPowN(double x, int n) {
    double p = 1.0;
    for (int k = 0; k < n; ++k) p *= x;
    return p;
}
// log(1 + u), u >= 0 (GLSL has no double log): 2 atanh(u / (2 + u)) as its series up to
// u = 1 (z <= 1/3, 20 terms: below double rounding), the float log beyond (float accuracy).
double DiskLog1p(double u) {
    if (u > 1.0) return double(log(float(1.0LF + u)));
    const double z = u / (2.0 + u), z2 = z * z;
    double sum = 0.0, power = z;
    for (int k = 0; k < 20; ++k) {
        sum += power / double(2 * k + 1);
        power *= z2;
    }
    return 2.0 * sum;
}
#endif

// ---------------------------------------------------------------------------------------
// One point's optics and its prepared disk.

struct DiskOptics {
    double wavelength HOLO_DISK_INIT(0.0);   // metres
    double pitch HOLO_DISK_INIT(0.0);        // metres
    double radiusScale HOLO_DISK_INIT(1.0);  // r of Eq. 5
    double tanThetaMax HOLO_DISK_INIT(0.0);  // grating equation, sin(theta_max) = lambda / (2 p)
    bool inverseR HOLO_DISK_INIT(false);     // multiply the wave by 1 / R
    bool allowSeries HOLO_DISK_INIT(true);   // false: always the exact form (for benchmarks and tests)
    // DESIGN.md "Colour and amplitude": true (hologram.amplitude = "energy"), a point of
    // amplitude a puts energy a^2 on the plane, spread over the pixel centres its disk covers
    // (DiskPixelAmplitude); false ("paper"), every covered pixel receives a itself.
    bool energyAmplitude HOLO_DISK_INIT(false);
};

struct DiskRow {
    int begin HOLO_DISK_INIT(0);  // grid columns [begin, end) with rho <= rho_max (end <= begin: none)
    int end HOLO_DISK_INIT(0);
    double dyUp HOLO_DISK_INIT(0.0);  // hologram-space offset of the row from the centre, pixels (y up)
};

// What the pixel centres a disk covers add up to: their number, and the sum of 1 / R^2 over
// them (R in pixels, clamped to R >= 1/2 as the kernel clamps it), on the unbounded grid (the
// disk's energy does not depend on where the plane's edges cut it).
struct DiskCoverage {
    double pixels HOLO_DISK_INIT(0.0);
    double inverseR2 HOLO_DISK_INIT(0.0);
};

struct PreparedDisk {
    double column HOLO_DISK_INIT(0.0);  // centre on the grid, fractional pixel indices
    double row HOLO_DISK_INIT(0.0);
    double radius HOLO_DISK_INIT(0.0);  // Eq. 5: rho_max / p
    double radiusSquared HOLO_DISK_INIT(0.0);
    double baseTurns HOLO_DISK_INIT(0.0);    // (k d' + phi) / 2 pi reduced to [0, 1), in double
    double depthPixels HOLO_DISK_INIT(0.0);  // d' / p
    double pitchTurns HOLO_DISK_INIT(0.0);   // p / lambda: turns per pixel of path difference (exact form)
    // Series form: turns above baseTurns = sum_n phase[n] s^(n+1), s = rho^2 / p^2; the
    // series' constant term is folded into baseTurns and kept here too (for tests).
    double phase[kMaxPhaseTerms] HOLO_DISK_INIT({});
    double seriesOffsetTurns HOLO_DISK_INIT(0.0);
    // Amplitude: without inverseR amplitude[0] = a. With it, series form: a / R =
    // sum_n amplitude[n] s^n (1/m); exact form: amplitude[0] = a / p, divided by max(R/p, 1/2).
    double amplitude[kAmplitudeTerms] HOLO_DISK_INIT({});
    int phaseTerms HOLO_DISK_INIT(0);  // 0..kMaxPhaseTerms, or kExactPhase
    bool inverseR HOLO_DISK_INIT(false);
    HOLO_DISK_MASK segmentMask HOLO_DISK_INIT(kAllSegments);
};

// ---------------------------------------------------------------------------------------
// Which pixels a disk covers.

// floor and ceil to an integer by truncation, exact for |x| < 2^63: on baseline x86-64 (no
// SSE4.1 rounding instruction) std::floor and std::ceil are libm calls, and CoverDisk makes
// two per disk row for every point it prepares.
HOLO_DISK_ROW_FN int64_t FloorToInt(double x) {
    const int64_t t = int64_t(x);
    return t - int64_t(double(t) > x);
}
HOLO_DISK_ROW_FN int64_t CeilToInt(double x) {
    const int64_t t = int64_t(x);
    return t + int64_t(double(t) < x);
}

// Columns of row j inside the disk centred at (column, row): (i - column)^2 + (j - row)^2 <=
// radiusSquared. The one definition of which pixels a disk covers.
HOLO_DISK_ROW_FN DiskRow DiskRowOf(double column, double row, double radiusSquared, int j) {
    DiskRow r;
    r.begin = 0;
    r.end = 0;
    r.dyUp = row - double(j);
    const double rest = radiusSquared - r.dyUp * r.dyUp;
    if (rest < 0.0) return r;
    const double halfWidth = HOLO_DISK_SQRT(rest);
    r.begin = int(CeilToInt(column - halfWidth));
    r.end = int(FloorToInt(column + halfWidth)) + 1;
    return r;
}

// Sum of end - begin over the rows j0..j1 of DiskRowOf that hold pixels: the pixel count of
// CoverDisk. The scalar form is the definition; on the CPU CountDiskPixels (cover.cpp) gives the
// same count from the same expressions in SIMD lanes.
HOLO_DISK_FN double CountDiskPixelsScalar(double column, double row, double radiusSquared, int j0, int j1) {
    double pixels = 0.0;
    for (int j = j0; j <= j1; ++j) {
        const DiskRow r = DiskRowOf(column, row, radiusSquared, j);
        if (r.end > r.begin) pixels += double(r.end - r.begin);
    }
    return pixels;
}
#ifdef __cplusplus
#if defined(__CUDACC__) || defined(__HIPCC__)
#define HOLO_DISK_COUNT_PIXELS CountDiskPixelsScalar
#else
double CountDiskPixels(double column, double row, double radiusSquared, int j0, int j1);
#define HOLO_DISK_COUNT_PIXELS CountDiskPixels
#endif
#else
#define HOLO_DISK_COUNT_PIXELS CountDiskPixelsScalar
#endif

// ---------------------------------------------------------------------------------------
// Energy of a disk (DESIGN.md "Colour and amplitude").

// Rows j with (row - j)^2 <= radiusSquared, and in each the columns of DiskRowOf: the same
// expressions, so that the count is exactly the set of pixels the kernel writes. The 1 / R^2
// sum is exact for small disks; above kExactInverseR2Pixels pixels it is the disk's mean,
// ln(1 + rho_max^2 / d'^2) / rho_max^2 per pixel (R varies by under 0.3% across a disk at
// r tan(theta_max) <= 0.08, so the mean differs from the lattice sum by far less than float
// rounding of the amplitude).
HOLO_DISK_FN DiskCoverage CoverDisk(double column, double row, double radiusSquared, double depthPixels,
                                    bool inverseR) {
    DiskCoverage cover;
    cover.pixels = 0.0;
    cover.inverseR2 = 0.0;
    if (!(radiusSquared >= 0.0)) return cover;
    const double radius = HOLO_DISK_SQRT(radiusSquared);
    const double depth2 = depthPixels * depthPixels;
    const int j0 = int(FloorToInt(row - radius)) - 1, j1 = int(CeilToInt(row + radius)) + 1;
    cover.pixels = HOLO_DISK_COUNT_PIXELS(column, row, radiusSquared, j0, j1);
    if (!inverseR) return cover;
    if (cover.pixels > kExactInverseR2Pixels && radiusSquared > 0.0) {
        cover.inverseR2 = cover.pixels * HOLO_DISK_LOG1P(radiusSquared / depth2) / radiusSquared;
        return cover;
    }
    for (int j = j0; j <= j1; ++j) {
        const DiskRow r = DiskRowOf(column, row, radiusSquared, j);
        for (int i = r.begin; i < r.end; ++i) {
            const double dx = double(i) - column;
            cover.inverseR2 += 1.0 / HOLO_DISK_MAX(dx * dx + r.dyUp * r.dyUp + depth2, 0.25);
        }
    }
    return cover;
}

// The factor on a point's amplitude a that makes the disk's energy a^2 under the energy rule:
// every covered pixel gets a / sqrt(N), or with 1/R, a / (sqrt(sum 1/R^2) R), R in pixels. In
// the kernel's units (1/R is applied in metres, a / R_metres) the 1/R factor carries the pitch.
HOLO_DISK_FN double DiskEnergyScale(HOLO_DISK_IN(DiskCoverage) cover, bool inverseR, double pitch) {
    if (inverseR) return cover.inverseR2 > 0.0 ? pitch / HOLO_DISK_SQRT(cover.inverseR2) : 0.0;
    return cover.pixels > 0.0 ? 1.0 / HOLO_DISK_SQRT(cover.pixels) : 0.0;
}

// ---------------------------------------------------------------------------------------
// The phase series.

// binom(1/2, n): sqrt(1 + u) = sum_n binom(1/2, n) u^n = 1 + u/2 - u^2/8 + u^3/16 - 5u^4/128 ...
HOLO_DISK_FN double SqrtSeriesCoefficient(int n) {
    double c = 1.0;
    for (int k = 0; k < n; ++k) c *= (0.5 - double(k)) / double(k + 1);
    return c;
}

// Bound (turns) on the error of the degree-n economised series of D (sqrt(1 + u) - 1) on
// [0, uMax] (see PhaseSeries): removing the u^(n+1) term with a shifted Chebyshev polynomial
// costs |a_(n+1)| uMax^(n+1) / 2^(2n+1); the Taylor tail beyond u^(n+1) alternates with
// decreasing terms for u < 1, so it is at most |a_(n+2)| uMax^(n+2). n = 0: the constant 0.
HOLO_DISK_FN double PhaseSeriesError(int n, double turnsScale, double uMax) {
    if (n == 0) return turnsScale * 0.5 * uMax;
    const double next = HOLO_DISK_ABS(SqrtSeriesCoefficient(n + 1)) * HOLO_DISK_POWN(uMax, n + 1);
    const double tail = HOLO_DISK_ABS(SqrtSeriesCoefficient(n + 2)) * HOLO_DISK_POWN(uMax, n + 2);
    return turnsScale * (next / HOLO_DISK_LDEXP(1.0, 2 * n + 1) + tail);
}

// Fewest terms whose bound is within toleranceTurns; kExactPhase when none up to
// kMaxPhaseTerms is (or uMax >= 1/2, where the series converges slowly).
HOLO_DISK_FN int PhaseSeriesTerms(double turnsScale, double uMax, double toleranceTurns) {
    if (!(uMax < 0.5)) return kExactPhase;
    for (int n = 0; n <= kMaxPhaseTerms; ++n)
        if (PhaseSeriesError(n, turnsScale, uMax) <= toleranceTurns) return n;
    return kExactPhase;
}

// The degree-`terms` polynomial for D (sqrt(1 + s / depth^2) - 1) on s in [0, sMax]
// (s = rho^2 / p^2, sMax = radius^2): Taylor to degree terms + 1, then the top term traded
// for the shifted Chebyshev polynomial T*_(terms+1)(s / sMax) (Chebyshev economisation: a
// near-minimax fit, about 2^(2 terms + 1) times more accurate than the truncated Taylor
// series, so that typically 2 terms do instead of 3). Writes disk.phase[n - 1], the
// coefficient of s^n, n = 1..terms, and returns the constant term (turns, to be added to the
// base phase).
HOLO_DISK_FN double PhaseSeries(int terms, double turnsScale, double uMax, double sMax,
                                HOLO_DISK_INOUT(PreparedDisk) disk) {
    if (terms == 0) return 0.0;
    // In x = s / sMax: g_n = D a_n uMax^n.
    double g[kMaxPhaseTerms + 2];
    double previous[kMaxPhaseTerms + 2], current[kMaxPhaseTerms + 2], next[kMaxPhaseTerms + 2];
    for (int k = 0; k < kMaxPhaseTerms + 2; ++k) {
        g[k] = 0.0;
        previous[k] = 0.0;
        current[k] = 0.0;
    }
    for (int n = 1; n <= terms + 1; ++n)
        g[n] = turnsScale * SqrtSeriesCoefficient(n) * HOLO_DISK_POWN(uMax, n);
    // Coefficients of T*_m(x) = T_m(2x - 1): T*_0 = 1, T*_1 = 2x - 1, T*_(m+1) = 2 (2x - 1) T*_m - T*_(m-1).
    previous[0] = 1.0;
    current[0] = -1.0;
    current[1] = 2.0;
    for (int m = 1; m < terms + 1; ++m) {
        for (int k = 0; k < kMaxPhaseTerms + 2; ++k) next[k] = 0.0;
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
    const double scale = g[terms + 1] / HOLO_DISK_LDEXP(1.0, 2 * terms + 1);
    for (int k = 0; k <= terms; ++k) g[k] -= scale * current[k];
    double power = 1.0;
    for (int n = 1; n <= terms; ++n) {
        power *= sMax;
        disk.phase[n - 1] = g[n] / power;
    }
    return g[0];
}

// The segment mask as the recording plane sees it: a point beyond its plane (converging wave)
// sends the light that leaves it towards polar angle phi through the plane offset at phi + pi,
// so the plane's segment s carries the point's segment s + 8 (mod 16).
HOLO_DISK_FN HOLO_DISK_MASK ConvergingSegmentMask(HOLO_DISK_MASK mask) {
    return HOLO_DISK_MASK(((mask >> 8u) | (mask << 8u)) & 0xFFFFu);
}

// ---------------------------------------------------------------------------------------
// One point, prepared.

// Prepares a point at grid position (column, row) (fractional pixel indices: PlaneGeometry
// ColumnOf, RowOf), amplitude a and phase phi (rad), at signed distance `depth` from the
// recording plane (DESIGN.md "Propagation"): depth >= 0, the plane lies between the point and
// the viewer and records a diverging wave a exp(j (k R + phi)); depth < 0, the point lies
// beyond the plane (farther from the SLM) and the plane records the wave that converges onto
// it, a exp(j (pi + phi - k R)). The factor exp(j pi) is the focus's phase anomaly: a
// converging spherical wave comes out of its focus with its phase advanced by pi, so both forms
// propagate to the same field on the SLM (tested in pointfield_test.cpp against the paper's
// plane). The disk radius uses |depth|. The grid's pitch must be the optics' pitch.
HOLO_DISK_FN PreparedDisk PrepareDiskAt(HOLO_DISK_IN(DiskOptics) optics, double column, double row,
                                        double signedDepth, float amplitude, float phase,
                                        HOLO_DISK_MASK segmentMask) {
    const bool converging = signedDepth < 0.0;
    const double depth = converging ? -signedDepth : signedDepth;
    if (converging) segmentMask = ConvergingSegmentMask(segmentMask);
    PreparedDisk disk;
    for (int n = 0; n < kMaxPhaseTerms; ++n) disk.phase[n] = 0.0;
    for (int n = 0; n < kAmplitudeTerms; ++n) disk.amplitude[n] = 0.0;
    disk.column = column;
    disk.row = row;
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
            const double dx = HOLO_DISK_NEAREST(disk.column) - disk.column;
            const double dy = HOLO_DISK_NEAREST(disk.row) - disk.row;
            disk.radiusSquared = (dx * dx + dy * dy) * kWidenFactor + kWidenTerm;
            disk.radius = HOLO_DISK_SQRT(disk.radiusSquared);
            cover = CoverDisk(disk.column, disk.row, disk.radiusSquared, disk.depthPixels, optics.inverseR);
            widened = true;
        }
        amplitude = float(double(amplitude) * DiskEnergyScale(cover, optics.inverseR, optics.pitch));
    }

    const double turnsScale = depth / optics.wavelength;  // D = d' / lambda
    const double rt = optics.radiusScale * optics.tanThetaMax;
    const double uMax = rt * rt;
    // A widened disk reaches beyond u_max, where the series was not fitted: exact form.
    int terms = optics.allowSeries && !widened ? PhaseSeriesTerms(turnsScale, uMax, kPhaseSeriesTolerance / kDiskTwoPi)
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
        terms == kExactPhase ? 0.0 : PhaseSeries(terms, turnsScale, uMax, disk.radiusSquared, disk);
    double base = depth / optics.wavelength + double(phase) / kDiskTwoPi + disk.seriesOffsetTurns;
    if (converging) {
        // pi + phi - k R: every term of k R changes sign (series coefficients, the exact form's
        // turns per pixel), the half turn is added once.
        base = 0.5 + double(phase) / kDiskTwoPi - depth / optics.wavelength - disk.seriesOffsetTurns;
        disk.seriesOffsetTurns = -disk.seriesOffsetTurns;
        disk.pitchTurns = -disk.pitchTurns;
        for (int n = 0; n < kMaxPhaseTerms; ++n) disk.phase[n] = -disk.phase[n];
    }
    disk.baseTurns = base - HOLO_DISK_FLOOR(base);
    if (terms == kExactPhase) {
        disk.amplitude[0] = optics.inverseR ? double(amplitude) / optics.pitch : double(amplitude);
        return disk;
    }
    const double inverseDepth2 = optics.inverseR ? 1.0 / (disk.depthPixels * disk.depthPixels) : 0.0;
    if (optics.inverseR) {
        double g = double(amplitude) / depth;  // a / d' times binom(-1/2, n) / (d'/p)^(2n)
        for (int n = 0; n < kAmplitudeTerms; ++n) {
            disk.amplitude[n] = g;
            g *= (-0.5 - double(n)) / double(n + 1) * inverseDepth2;
        }
    } else {
        disk.amplitude[0] = double(amplitude);
    }
    return disk;
}

// ---------------------------------------------------------------------------------------
// Which tiles a disk reaches (the binning of the tile kernel and of the Vulkan splat).

// Grid pixel range [first, last] covered by [centre - radius, centre + radius], clipped to
// [0, size); false when empty.
HOLO_DISK_FN bool PixelRange(double centre, double radius, int size, HOLO_DISK_INOUT(int) first,
                             HOLO_DISK_INOUT(int) last) {
    const double lo = HOLO_DISK_CEIL(centre - radius), hi = HOLO_DISK_FLOOR(centre + radius);
    if (!(hi >= 0.0) || !(lo <= double(size) - 1.0) || lo > hi) return false;
    first = int(HOLO_DISK_MAX(lo, 0.0));
    last = int(HOLO_DISK_MIN(hi, double(size) - 1.0));
    return true;
}

// Whether a disk reaches the tile of pixels [colLo, colHi] x [rowLo, rowHi]: the tile's pixel
// nearest to the centre is within the disk.
HOLO_DISK_FN bool DiskReachesTile(double column, double row, double radiusSquared, int colLo, int colHi, int rowLo,
                                  int rowHi) {
    const double dx = column - HOLO_DISK_MIN(HOLO_DISK_MAX(column, double(colLo)), double(colHi));
    const double dy = row - HOLO_DISK_MIN(HOLO_DISK_MAX(row, double(rowLo)), double(rowHi));
    return dx * dx + dy * dy <= radiusSquared;
}

#ifdef __cplusplus
}  // namespace holo
#endif

#endif  // HOLO_SPLAT_DISK_MATH_H
