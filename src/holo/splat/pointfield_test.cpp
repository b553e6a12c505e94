// Tests of the point-field kernel against the physics (DESIGN.md "The optics in formulas"):
// the vectorised field against the double-precision reference, the fast trig's error, linearity,
// the disk limit (Eq. 5), angular segments (paper 3.4), determinism across thread counts, and
// the run-time SIMD target. Tolerances and the errors measured when they were written are in
// the comments (AVX3 on Zen 4 unless said otherwise).
#include "holo/splat/pointfield.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>
#include <tbb/global_control.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "holo/core/slm.h"
#include "holo/project/assign_math.h"
#include "holo/splat/psf.h"
#include "holo/util/error.h"

namespace holo {
namespace {

constexpr double kPitch = 4.5e-6;
constexpr double kGreen = 520e-9;
constexpr double kRed = 638e-9;
constexpr double kDepthMax = 9e-3;

PlaneGeometry Grid(int width, int height) { return PlaneGeometry{width, height, kPitch}; }

PointFieldSettings Settings(double wavelength = kGreen) {
    PointFieldSettings s;
    s.wavelength = wavelength;
    s.pitch = kPitch;
    return s;
}

double RelativeL2(const ComplexPlane& a, const ComplexPlane& b) {
    double diff = 0.0, norm = 0.0;
    for (std::size_t n = 0; n < a.size(); ++n) {
        diff += std::norm(std::complex<double>(a.data[n]) - std::complex<double>(b.data[n]));
        norm += std::norm(std::complex<double>(b.data[n]));
    }
    return std::sqrt(diff / norm);
}

bool SameBytes(const ComplexPlane& a, const ComplexPlane& b) {
    return a.size() == b.size() && std::memcmp(a.data.data(), b.data.data(), a.size() * sizeof(Complex)) == 0;
}

// Points over the grid and a margin beyond it (disks partially outside), depths uniform in
// [0, dMax] plus the special ones (0, sub-pixel, p/2, the maximum), some centred just off
// tile borders of `tile` and off the plane's edges.
HologramPoints RandomPoints(const PlaneGeometry& grid, int count, uint32_t seed, TileShape tile = {64, 16},
                            double dMax = kDepthMax) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    HologramPoints points;
    const double special[] = {0.0, 1e-9, 0.5 * kPitch, 2.2e-6, 1e-4, dMax, dMax * 0.999};
    for (int n = 0; n < count; ++n) {
        double column = -40.0 + unit(rng) * (grid.width + 80.0);
        double row = -40.0 + unit(rng) * (grid.height + 80.0);
        if (n % 5 == 1)
            column = tile.width * std::floor(unit(rng) * grid.width / tile.width) + (unit(rng) - 0.5);
        if (n % 5 == 2)
            row = tile.height * std::floor(unit(rng) * grid.height / tile.height) + (unit(rng) - 0.5);
        if (n % 7 == 3) column = unit(rng) < 0.5 ? unit(rng) - 0.7 : grid.width - 1 + unit(rng) - 0.3;
        double depth = n < int(std::size(special)) ? special[n] : dMax * unit(rng);
        const double x = (column - 0.5 * (grid.width - 1)) * grid.pitch;
        const double y = (0.5 * (grid.height - 1) - row) * grid.pitch;
        points.push_back(x, y, depth, float(0.5 + unit(rng)), float(kTwoPi * unit(rng)), uint8_t(n % 3));
    }
    return points;
}

ComplexPlane Field(const HologramPoints& points, const PointFieldSettings& settings,
                   const PlaneGeometry& grid, bool reference, const uint16_t* masks = nullptr,
                   KernelStats* stats = nullptr, int channel = -1) {
    ComplexPlane plane(grid.width, grid.height);
    if (reference)
        AddPointFieldReference(points, channel, settings, grid, plane, masks, stats);
    else
        AddPointField(points, channel, settings, grid, plane, masks, stats);
    return plane;
}

// Runs `body` once per SIMD target compiled in and supported by this CPU.
template <class Body>
void ForEachTarget(Body&& body) {
    for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
        hwy::SetSupportedTargetsForTest(target);
        SCOPED_TRACE(hwy::TargetName(target));
        EXPECT_EQ(std::string(ActiveSimdTarget()), hwy::TargetName(target));
        body(hwy::TargetName(target));
    }
    hwy::SetSupportedTargetsForTest(0);
}

// ---------------------------------------------------------------------------------------

TEST(PointFieldKernel, ReportsRuntimeSimdTarget) {
    const std::string active = ActiveSimdTarget();
    std::printf("point-field kernel SIMD target: %s\n", active.c_str());
    // The dispatcher runs the best target compiled in that this CPU supports (lowest bit).
    const std::vector<int64_t> targets = hwy::SupportedAndGeneratedTargets();
    ASSERT_FALSE(targets.empty());
    EXPECT_EQ(active, hwy::TargetName(targets.front()));
}

// Tolerance 1e-4 relative L2 (the kernel's float rounding and the polynomial sincos).
// Measured 7.8e-6 on AVX3 and AVX2, 7.9e-6 on SSE4, SSSE3 and SCALAR (the sine polynomial's
// 6e-6 and the economised phase series' 2.5e-5 rad bound).
TEST(PointFieldKernel, MatchesReferenceAccurate) {
    const PlaneGeometry grid = Grid(300, 200);
    const HologramPoints points = RandomPoints(grid, 60, 1);
    PointFieldSettings settings = Settings();
    settings.tile = {64, 16};
    const ComplexPlane reference = Field(points, settings, grid, true);
    ForEachTarget([&](const char* target) {
        const double error = RelativeL2(Field(points, settings, grid, false), reference);
        std::printf("  %s: relative L2 error %.2e\n", target, error);
        EXPECT_LT(error, 1e-4);
    });
    // Default tile shape and the red channel's wider disks.
    PointFieldSettings red = Settings(kRed);
    EXPECT_LT(RelativeL2(Field(points, red, grid, false), Field(points, red, grid, true)), 1e-4);
}

// Same tolerance with 1/R (the series for 1/R, and the exact form with R >= p/2 near d' = 0).
// Measured 6.1e-6 (AVX3, AVX2), 6.2e-6 (SSE4, SSSE3, SCALAR).
TEST(PointFieldKernel, MatchesReferenceInverseR) {
    const PlaneGeometry grid = Grid(300, 200);
    const HologramPoints points = RandomPoints(grid, 60, 2);
    PointFieldSettings settings = Settings();
    settings.inverseR = true;
    settings.tile = {64, 16};
    const ComplexPlane reference = Field(points, settings, grid, true);
    ForEachTarget([&](const char* target) {
        const double error = RelativeL2(Field(points, settings, grid, false), reference);
        std::printf("  %s: relative L2 error %.2e\n", target, error);
        EXPECT_LT(error, 1e-4);
    });
}

// The exact form (no series): forced, and chosen by itself for a large radius scale where
// u_max = (r tan theta_max)^2 is too big for kMaxPhaseTerms. Tolerance 1e-4; measured
// 7.2e-6 (forced), 5.7e-6 (forced, 1/R), 2.6e-5 (r = 12).
// The float kernel's phase error grows with the phase accumulated across the disk,
// about 6e-8 * 2 pi * (d'/lambda) (sqrt(1 + u_max) - 1) rad: 1e-5 rad at r = 1 and 9 mm, but
// 3e-4 rad for r = 12 at 2 mm (a radius far beyond the grating limit, r > 1 aliases anyway),
// so the r = 12 case keeps depths below 0.3 mm (at most 125 turns across a disk).
TEST(PointFieldKernel, ExactFormMatchesReference) {
    const PlaneGeometry grid = Grid(240, 160);
    const HologramPoints points = RandomPoints(grid, 40, 3);
    PointFieldSettings forced = Settings();
    forced.allowSeries = false;
    const double errorForced =
        RelativeL2(Field(points, forced, grid, false), Field(points, forced, grid, true));
    forced.inverseR = true;
    const double errorInverseR =
        RelativeL2(Field(points, forced, grid, false), Field(points, forced, grid, true));
    PointFieldSettings wide = Settings();
    wide.radiusScale = 12.0;
    const DiskOptics optics = MakeDiskOptics(wide);
    EXPECT_EQ(PrepareDisk(optics, grid, 0, 0, 3e-4, 1, 0).phaseTerms, kExactPhase);
    const HologramPoints shallow = RandomPoints(grid, 40, 3, {64, 16}, 3e-4);
    const double errorWide = RelativeL2(Field(shallow, wide, grid, false), Field(shallow, wide, grid, true));
    std::printf("  exact form: relative L2 error %.2e, with 1/R %.2e, r = 12 %.2e\n", errorForced,
                errorInverseR, errorWide);
    EXPECT_LT(errorForced, 1e-4);
    EXPECT_LT(errorInverseR, 1e-4);
    EXPECT_LT(errorWide, 1e-4);
}

// The paper's parabolic sine/cosine. Per sample over t in [-1/2, 1/2] (phase 2 pi t):
// measured max |sin error| = |cos error| = 0.0560, max phase error 0.0448 rad, amplitude of
// the pair between 1 (at multiples of 90 degrees) and 1.0607 (odd multiples of 45 degrees).
// Field level on random points: relative L2 error against the accurate field measured
// 0.051 (bound 0.08); the fast kernel against the paper's formula evaluated in double: 5.6e-6
// (bound 1e-4: the same function).
TEST(PointFieldKernel, FastTrigErrorIsBounded) {
    double maxSin = 0, maxCos = 0, maxPhase = 0, minAmp = 2, maxAmp = 0;
    for (int n = 0; n <= 200000; ++n) {
        const float t = -0.5f + float(n) / 200000.0f;
        float s, c;
        SinCosTurnsFast(t, s, c);
        const double x = kTwoPi * double(t);
        maxSin = std::max(maxSin, std::abs(s - std::sin(x)));
        maxCos = std::max(maxCos, std::abs(c - std::cos(x)));
        maxPhase = std::max(maxPhase, std::abs(std::remainder(std::atan2(double(s), double(c)) - x, kTwoPi)));
        const double amp = std::hypot(double(s), double(c));
        minAmp = std::min(minAmp, amp);
        maxAmp = std::max(maxAmp, amp);
    }
    std::printf("  fast trig: |sin err| %.4f |cos err| %.4f phase err %.4f rad amplitude [%.4f, %.4f]\n",
                maxSin, maxCos, maxPhase, minAmp, maxAmp);
    EXPECT_LT(maxSin, 0.057);
    EXPECT_LT(maxCos, 0.057);
    EXPECT_LT(maxPhase, 0.045);
    EXPECT_GT(minAmp, 1.0 - 1e-6);
    EXPECT_LT(maxAmp, 1.061);

    const PlaneGeometry grid = Grid(300, 200);
    const HologramPoints points = RandomPoints(grid, 60, 4);
    PointFieldSettings fast = Settings();
    fast.trig = TrigMode::Fast;
    const ComplexPlane fastField = Field(points, fast, grid, false);
    const double vsAccurate = RelativeL2(fastField, Field(points, Settings(), grid, true));
    const double vsPaper = RelativeL2(fastField, Field(points, fast, grid, true));
    std::printf(
        "  fast field: relative L2 %.3f against accurate, %.2e against the paper's formula in double\n",
        vsAccurate, vsPaper);
    EXPECT_LT(vsAccurate, 0.08);
    EXPECT_GT(vsAccurate, 0.02);  // it is an approximation, and the test can tell
    EXPECT_LT(vsPaper, 1e-4);
    const ComplexPlane paper = Field(points, fast, grid, true);
    ForEachTarget(
        [&](const char* target) { EXPECT_LT(RelativeL2(Field(points, fast, grid, false), paper), 1e-4); });
}

// Linearity: the field of A u B equals the field of A plus the field of B, and adding onto a
// plane adds to what is there. Float sums in another order: tolerance 1e-6, measured 6.1e-8.
TEST(PointFieldKernel, Superposition) {
    const PlaneGeometry grid = Grid(256, 160);
    const HologramPoints a = RandomPoints(grid, 30, 5), b = RandomPoints(grid, 30, 6);
    HologramPoints both = a;
    both.append(b, 0, b.size());
    const PointFieldSettings settings = Settings();
    const ComplexPlane fieldBoth = Field(both, settings, grid, false);
    ComplexPlane sum = Field(a, settings, grid, false);
    AddPointField(b, -1, settings, grid, sum);
    const double error = RelativeL2(sum, fieldBoth);
    std::printf("  superposition: relative L2 %.2e\n", error);
    EXPECT_LT(error, 1e-6);

    // Channel selection is a partition of the points.
    ComplexPlane channels(grid.width, grid.height);
    for (int c = 0; c < kChannels; ++c) AddPointField(both, c, settings, grid, channels);
    EXPECT_LT(RelativeL2(channels, fieldBoth), 1e-6);
}

// Eq. 5: exactly the pixels with rho <= rho_max = r d' tan(theta_max) receive the point, and
// each of them with |value| = a (no 1/R): counted against an independent long-double count.
TEST(PointFieldKernel, DiskLimit) {
    const PlaneGeometry grid = Grid(280, 260);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (double radiusScale : {1.0, 0.5, 0.25, 2.0}) {
        for (int n = 0; n < 6; ++n) {
            HologramPoints point;
            const double x = (unit(rng) - 0.5) * 40 * kPitch, y = (unit(rng) - 0.5) * 40 * kPitch;
            const double depth = kDepthMax * (0.05 + 0.95 * unit(rng));
            point.push_back(x, y, depth, 1.0f, 0.3f, 1);
            PointFieldSettings settings = Settings();
            settings.radiusScale = radiusScale;
            KernelStats stats;
            const ComplexPlane field = Field(point, settings, grid, false, nullptr, &stats);
            const long double sinT = kGreen / (2 * kPitch), tanT = sinT / std::sqrt(1 - sinT * sinT);
            const long double rhoMax = radiusScale * depth * tanT;
            uint64_t inside = 0, wrong = 0;
            for (int j = 0; j < grid.height; ++j)
                for (int i = 0; i < grid.width; ++i) {
                    const long double dx = grid.PixelX(i) - (long double)x,
                                      dy = grid.PixelY(j) - (long double)y;
                    const bool in = dx * dx + dy * dy <= rhoMax * rhoMax;
                    inside += in;
                    const float magnitude = std::abs(field(i, j));
                    wrong += in ? std::abs(magnitude - 1.0f) > 1e-4f : magnitude != 0.0f;
                }
            EXPECT_EQ(stats.fragments, inside) << "r " << radiusScale << " depth " << depth;
            EXPECT_EQ(wrong, 0u) << "r " << radiusScale << " depth " << depth;
            EXPECT_GT(inside, 0u);
        }
    }
}

// Paper 3.4 segments: mask 0x0001 fills only offsets at polar angle [0, 22.5 deg) (y up);
// the 16 one-segment fields add up to the full field (tolerance 1e-5, measured 3.6e-6: a run
// that starts mid-row rounds its first offset dx0 to float on its own); all-ones is no mask
// (same bytes); random masks match the reference, which uses atan2 (tolerance 1e-4,
// measured 6.9e-6).
TEST(PointFieldKernel, SegmentMasks) {
    const PlaneGeometry grid = Grid(260, 240);
    HologramPoints point;
    const double x = 3.3 * kPitch, y = -2.7 * kPitch;  // off the pixel lattice: no angle ties
    point.push_back(x, y, 6e-3, 1.0f, 0.0f, 1);
    const PointFieldSettings settings = Settings();
    const uint16_t first = 0x0001;
    KernelStats stats;
    const ComplexPlane segment0 = Field(point, settings, grid, false, &first, &stats);
    const double rhoMax =
        DiskRadius(1.0, 6e-3, kGreen / (2 * kPitch) / std::sqrt(1 - std::pow(kGreen / (2 * kPitch), 2)));
    uint64_t expected = 0, wrong = 0;
    for (int j = 0; j < grid.height; ++j)
        for (int i = 0; i < grid.width; ++i) {
            const double dx = grid.PixelX(i) - x, dy = grid.PixelY(j) - y;
            const double angle = std::atan2(dy, dx) * 180.0 / kPi;  // (-180, 180], y up
            const bool in = dx * dx + dy * dy <= rhoMax * rhoMax && angle >= 0.0 && angle < 22.5;
            expected += in;
            wrong += in != (segment0(i, j) != Complex(0.0f));
        }
    EXPECT_GT(expected, 500u);
    EXPECT_EQ(wrong, 0u);
    EXPECT_EQ(stats.fragments, expected);

    ComplexPlane sum(grid.width, grid.height);
    for (int s = 0; s < kDiskSegments; ++s) {
        const uint16_t mask = uint16_t(1u << s);
        AddPointField(point, -1, settings, grid, sum, &mask);
    }
    EXPECT_LT(RelativeL2(sum, Field(point, settings, grid, false)), 1e-5);

    const HologramPoints points = RandomPoints(grid, 40, 8);
    std::vector<uint16_t> allOnes(points.size(), kAllSegments), random(points.size());
    std::mt19937 rng(9);
    for (uint16_t& m : random) m = uint16_t(rng());
    EXPECT_TRUE(SameBytes(Field(points, settings, grid, false, allOnes.data()),
                          Field(points, settings, grid, false)));
    const double error = RelativeL2(Field(points, settings, grid, false, random.data()),
                                    Field(points, settings, grid, true, random.data()));
    std::printf("  random masks: relative L2 %.2e\n", error);
    EXPECT_LT(error, 1e-4);
}

// DESIGN.md "Time multiplexing": same bytes whatever the thread count.
TEST(PointFieldKernel, DeterministicAcrossThreadCounts) {
    const PlaneGeometry grid = Grid(600, 400);
    const HologramPoints points = RandomPoints(grid, 300, 10);
    const PointFieldSettings settings = Settings();
    ComplexPlane one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = Field(points, settings, grid, false);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = Field(points, settings, grid, false);
    }
    EXPECT_TRUE(SameBytes(one, two));
}

TEST(PointFieldKernel, RejectsImpossibleInput) {
    const PlaneGeometry grid = Grid(32, 32);
    ComplexPlane plane(32, 32);
    HologramPoints points;
    points.push_back(0, 0, 1e-3, 1, 0, 0);
    PointFieldSettings bad = Settings();
    bad.wavelength = 2 * kPitch;
    EXPECT_THROW(AddPointField(points, -1, bad, grid, plane), InputError);
    HologramPoints negative;
    negative.push_back(0, 0, -1e-3, 1, 0, 0);
    EXPECT_THROW(AddPointField(negative, -1, Settings(), grid, plane), InputError);
}

// ---------------------------------------------------------------------------------------
// psf.h

// Polynomial sincos: tolerance 1e-5 (phase error in rad ~ the sin/cos error); measured
// 6.2e-6 (sin) and 1.3e-6 (cos), the values of the Remez fit evaluated in float.
TEST(PointFieldPsf, AccurateSinCosError) {
    double maxError = 0.0;
    for (int n = 0; n <= 200000; ++n) {
        const float t = -0.5f + float(n) / 200000.0f;
        float s, c;
        SinCosTurnsAccurate(t, s, c);
        maxError =
            std::max({maxError, std::abs(s - std::sin(kTwoPi * t)), std::abs(c - std::cos(kTwoPi * t))});
    }
    std::printf("  accurate sincos: max error %.2e\n", maxError);
    EXPECT_LT(maxError, 1e-5);
}

// The per-point phase series (turns above k d' + phi, economised, its constant included)
// against sqrt(1 + u) - 1 in long double, over the whole disk, for the three wavelengths,
// depths up to 9 mm and radius scales up to 4: error below kPhaseSeriesTolerance = 2.5e-5 rad
// (measured max 2.49e-5 rad: the bound is tight); the 1/R series below 1e-6 relative
// (measured 7.0e-7). At r = 1 every point needs at most 2 terms.
TEST(PointFieldPsf, PhaseSeriesWithinTolerance) {
    double worstPhase = 0.0, worstAmplitude = 0.0;
    int maxTermsAtUnitRadius = 0;
    const PlaneGeometry grid = Grid(100, 100);
    for (double lambda : {638e-9, 520e-9, 450e-9})
        for (double r : {0.25, 1.0, 2.0, 4.0})
            for (int n = 1; n <= 60; ++n) {
                const double depth = kDepthMax * n / 60.0;
                const DiskOptics optics = MakeDiskOptics(lambda, kPitch, r, true);
                const PreparedDisk disk = PrepareDisk(optics, grid, 0, 0, depth, 1.0f, 0.0f);
                if (disk.phaseTerms == kExactPhase) continue;
                if (r == 1.0) maxTermsAtUnitRadius = std::max(maxTermsAtUnitRadius, disk.phaseTerms);
                for (int k = 0; k <= 400; ++k) {
                    const long double s = disk.radiusSquared * k / 400.0L;
                    long double series = disk.seriesOffsetTurns, power = 1, amplitude = 0;
                    for (int m = 0; m < kMaxPhaseTerms; ++m) series += disk.phase[m] * (power *= s);
                    power = 1;
                    for (int m = 0; m < kAmplitudeTerms; ++m, power *= s)
                        amplitude += disk.amplitude[m] * power;
                    const long double dp = disk.depthPixels;
                    const long double exact = depth / lambda * (std::sqrt(1.0L + s / (dp * dp)) - 1.0L);
                    const long double radius = std::sqrt(s + dp * dp) * kPitch;
                    worstPhase = std::max(worstPhase, double(std::abs(series - exact) * kTwoPi));
                    worstAmplitude = std::max(worstAmplitude, double(std::abs(amplitude * radius - 1.0L)));
                }
            }
    std::printf(
        "  phase series: max error %.2e rad, 1/R series: max relative error %.2e, %d terms at r = 1\n",
        worstPhase, worstAmplitude, maxTermsAtUnitRadius);
    EXPECT_LT(worstPhase, kPhaseSeriesTolerance);
    EXPECT_LT(worstAmplitude, kAmplitudeSeriesTolerance);
    EXPECT_LE(maxTermsAtUnitRadius, 2);
}

// The scalar per-fragment path of psf.h (what a GPU backend would run: DiskRowAt,
// VisibleRuns, RowConstantsAt, FragmentValue) against the double reference, with random
// masks and 1/R. Tolerance 1e-4 relative L2; measured 6.5e-6, with 1/R 5.6e-6.
TEST(PointFieldPsf, ScalarFragmentPathMatchesReference) {
    const PlaneGeometry grid = Grid(200, 150);
    const HologramPoints points = RandomPoints(grid, 30, 12);
    std::vector<uint16_t> masks(points.size());
    std::mt19937 rng(13);
    for (uint16_t& m : masks) m = uint16_t(rng() | 0x0101);
    for (bool inverseR : {false, true}) {
        PointFieldSettings settings = Settings();
        settings.inverseR = inverseR;
        const DiskOptics optics = MakeDiskOptics(settings);
        ComplexPlane scalar(grid.width, grid.height);
        for (std::size_t n = 0; n < points.size(); ++n) {
            const PreparedDisk disk = PrepareDisk(optics, grid, points.x[n], points.y[n], points.depth[n],
                                                  points.amplitude[n], points.phase[n], masks[n]);
            for (int j = 0; j < grid.height; ++j) {
                const DiskRow row = DiskRowAt(disk, j);
                ColumnRun runs[8];
                const int count =
                    VisibleRuns(disk, row.dyUp, std::max(row.begin, 0), std::min(row.end, grid.width), runs);
                const RowConstants constants = RowConstantsAt(disk, row.dyUp);
                for (int r = 0; r < count; ++r)
                    for (int i = runs[r].begin; i < runs[r].end; ++i) {
                        float re, im;
                        FragmentValue(disk, constants, float(i - disk.column), false, re, im);
                        scalar(i, j) += Complex(re, im);
                    }
            }
        }
        const double error = RelativeL2(scalar, Field(points, settings, grid, true, masks.data()));
        std::printf("  scalar path%s: relative L2 %.2e\n", inverseR ? " (1/R)" : "", error);
        EXPECT_LT(error, 1e-4);
    }
}

// The comparison-based segment index against atan2, away from the boundaries (ties).
TEST(PointFieldPsf, SegmentOfOffsetMatchesAtan2) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> offset(-100.0, 100.0);
    int checked = 0;
    for (int n = 0; n < 100000; ++n) {
        const double dx = offset(rng), dy = offset(rng);
        double angle = std::atan2(dy, dx);
        if (angle < 0) angle += kTwoPi;
        const double position = angle / (kTwoPi / kDiskSegments);
        if (std::abs(position - std::round(position)) < 1e-9) continue;
        EXPECT_EQ(SegmentOfOffset(dx, dy), int(position) % kDiskSegments) << dx << " " << dy;
        ++checked;
    }
    EXPECT_GT(checked, 99000);
    EXPECT_EQ(SegmentOfOffset(0.0, 0.0), 0);
    EXPECT_EQ(SegmentOfOffset(-1.0, 0.0), 8);
    EXPECT_EQ(SegmentOfOffset(0.0, 1.0), 4);    // 90 degrees starts segment 4
    EXPECT_EQ(SegmentOfOffset(1.0, 1.0), 2);    // 45 degrees starts segment 2
    EXPECT_EQ(SegmentOfOffset(0.0, -1.0), 12);  // 270 degrees
}

}  // namespace
}  // namespace holo

namespace holo {
namespace {

// All channels in one pass equal three single-channel calls, byte for byte (the same disks
// are added to each tile in the same order), with and without segment masks.
TEST(PointFieldChannels, OnePassEqualsOneCallPerChannel) {
    HologramPoints points;
    uint64_t state = 42;
    auto unit = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1.0p-53;
    };
    const PlaneGeometry grid{300, 200, 4.5e-6};
    std::vector<uint16_t> masks;
    for (int i = 0; i < 600; ++i) {
        points.push_back((unit() - 0.5) * 300 * 4.5e-6, (unit() - 0.5) * 200 * 4.5e-6, 2e-3 * unit(), 1.0f,
                         float(6.28 * unit()), uint8_t(i % 3));
        masks.push_back(uint16_t(unit() * 65536));
    }
    std::array<PointFieldSettings, kChannels> settings;
    const double lambdas[3] = {638e-9, 520e-9, 450e-9};
    for (int c = 0; c < kChannels; ++c) {
        settings[c].wavelength = lambdas[c];
        settings[c].pitch = 4.5e-6;
    }
    for (const uint16_t* m : {static_cast<const uint16_t*>(nullptr), static_cast<const uint16_t*>(masks.data())}) {
        std::array<ComplexPlane, kChannels> together, separate;
        for (int c = 0; c < kChannels; ++c) together[c] = separate[c] = ComplexPlane(grid.width, grid.height);
        KernelStats one, three;
        AddPointFields(points, settings, grid, {&together[0], &together[1], &together[2]}, m, &one);
        for (int c = 0; c < kChannels; ++c) AddPointField(points, c, settings[c], grid, separate[c], m, &three);
        EXPECT_EQ(one.fragments, three.fragments);
        EXPECT_GT(one.fragments, 0u);
        for (int c = 0; c < kChannels; ++c)
            EXPECT_EQ(std::memcmp(together[c].data.data(), separate[c].data.data(), together[c].size() * sizeof(Complex)), 0)
                << "channel " << c;
    }
}

// CheckHologramPoints runs in blocks on all cores: the message is the lowest failing point's
// whichever block finds one first, for each kind of bad value, with one thread and with all.
TEST(PointFieldInput, ChecksNameTheLowestFailingPoint) {
    HologramPoints points;
    for (int i = 0; i < 200000; ++i) points.push_back(1e-4, -1e-4, 1e-3, 1.0f, 0.5f, uint8_t(i % 3));
    CheckHologramPoints(points);  // all good: no throw
    auto expectMessage = [&](HologramPoints bad, const char* expected) {
        for (int threads : {1, 2}) {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
            try {
                CheckHologramPoints(bad);
                ADD_FAILURE() << "no error for " << expected;
            } catch (const InputError& e) {
                EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
            }
        }
    };
    HologramPoints bad = points;
    bad.depth[150001] = -1.0;
    bad.x[70001] = NAN;
    bad.amplitude[190000] = INFINITY;
    expectMessage(bad, "point 70001: position");
    bad.depth[3] = -2e-3;
    expectMessage(bad, "point 3: depth");
    bad = points;
    bad.phase[123456] = NAN;
    bad.channel[123457] = 3;
    expectMessage(bad, "point 123456: amplitude");
    bad.phase[123456] = 0.0f;
    expectMessage(bad, "point 123457: channel 3 must be 0, 1 or 2");
}

}  // namespace
}  // namespace holo
