// The energy rule of DESIGN.md "Colour and amplitude": a point's energy on the WRP is its
// amplitude squared whatever its depth, channel, radius scale or 1/R option, against a direct
// sum of |U|^2 over the plane; the paper's constant-amplitude disk grows as d'^2 instead; a
// disk that covers no pixel centre gives its energy to the nearest pixel; the fast kernel and
// the double-precision reference agree on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "holo/core/slm.h"
#include "holo/splat/pointfield.h"
#include "holo/splat/psf.h"

namespace holo {
namespace {

constexpr double kPitch = 4.5e-6;
const double kWavelengths[3] = {638e-9, 520e-9, 450e-9};

double Energy(const ComplexPlane& plane) {
    double sum = 0.0;
    for (const Complex& v : plane.data) sum += std::norm(std::complex<double>(v));
    return sum;
}

// One point of amplitude `a` at depth `depth` (centred at an off-grid position), alone on a
// plane big enough for its whole disk; its energy on the plane.
double PointEnergy(double wavelength, double depth, double radiusScale, AmplitudeRule rule, bool inverseR,
                   bool reference = false, float a = 0.75f) {
    PointFieldSettings s;
    s.wavelength = wavelength;
    s.pitch = kPitch;
    s.radiusScale = radiusScale;
    s.amplitude = rule;
    s.inverseR = inverseR;
    const PlaneGeometry grid{384, 384, kPitch};  // rho_max at 9 mm, red: 142 pixels
    HologramPoints points;
    points.push_back(0.37 * kPitch, -0.21 * kPitch, depth, a, 0.4f, 1);
    ComplexPlane plane(grid.width, grid.height);
    if (reference)
        AddPointFieldReference(points, -1, s, grid, plane);
    else
        AddPointField(points, -1, s, grid, plane);
    return Energy(plane);
}

// Item 6 of the fidelity work: two points of equal radiance at d' = 1 mm and 8 mm, in each
// channel, at r = 1 and r = 1/4, with and without 1/R, put energies within 2% of each other
// on the WRP. Measured: every energy within 2e-6 of a^2 (float rounding of the per-pixel
// amplitude), so the ratios are 1 to 4e-6. The paper's constant amplitude gives ratios of
// 61.5 to 64.9 (the disk's pixel count, (8 / 1)^2 up to the lattice).
TEST(SplatEnergy, IndependentOfDepthChannelRadiusScaleAndInverseR) {
    const double a2 = 0.75 * 0.75;
    double worstEnergy = 0.0, paperLow = 1e9, paperHigh = 0.0;
    for (double lambda : kWavelengths)
        for (double r : {1.0, 0.25})
            for (bool inverseR : {false, true}) {
                const std::string where = "lambda " + std::to_string(lambda) + " r " + std::to_string(r) +
                                          (inverseR ? " 1/R" : "");
                const double near = PointEnergy(lambda, 1e-3, r, AmplitudeRule::Energy, inverseR);
                const double far = PointEnergy(lambda, 8e-3, r, AmplitudeRule::Energy, inverseR);
                EXPECT_NEAR(far / near, 1.0, 0.02) << where;
                worstEnergy = std::max({worstEnergy, std::abs(near / a2 - 1.0), std::abs(far / a2 - 1.0)});
                EXPECT_NEAR(near / a2, 1.0, 1e-4) << where;
                EXPECT_NEAR(far / a2, 1.0, 1e-4) << where;
                if (!inverseR) {
                    const double paperNear = PointEnergy(lambda, 1e-3, r, AmplitudeRule::Paper, false);
                    const double paperFar = PointEnergy(lambda, 8e-3, r, AmplitudeRule::Paper, false);
                    EXPECT_GT(paperFar / paperNear, 50.0) << where;
                    paperLow = std::min(paperLow, paperFar / paperNear), paperHigh = std::max(paperHigh, paperFar / paperNear);
                }
            }
    RecordProperty("worst_energy_error", std::to_string(worstEnergy));
    RecordProperty("paper_ratio", std::to_string(paperLow) + " to " + std::to_string(paperHigh));
}

// The double-precision reference implements the rule with its own pixel count: the same
// energies (measured within 1.1e-5: the kernel's per-pixel amplitude and sum are float).
TEST(SplatEnergy, ReferenceAgrees) {
    for (bool inverseR : {false, true}) {
        for (double depth : {0.0, 2e-6, 1e-3, 8e-3}) {
            const double fast = PointEnergy(520e-9, depth, 0.5, AmplitudeRule::Energy, inverseR);
            const double slow = PointEnergy(520e-9, depth, 0.5, AmplitudeRule::Energy, inverseR, true);
            EXPECT_NEAR(fast / slow, 1.0, 3e-5) << depth << (inverseR ? " 1/R" : "");
        }
    }
}

// A point on the WRP (d' = 0) or a few micrometres behind it covers no pixel centre; its
// energy goes to the nearest pixel (exactly one here: the point sits off every tie), so no
// point vanishes. Under the paper's rule such points give nothing.
TEST(SplatEnergy, PixelLessDiskGivesItsEnergyToTheNearestPixel) {
    for (double depth : {0.0, 1e-6, 5e-6}) {
        PointFieldSettings s;
        s.wavelength = 450e-9;
        s.pitch = kPitch;
        s.amplitude = AmplitudeRule::Energy;
        const PlaneGeometry grid{16, 16, kPitch};
        HologramPoints points;
        points.push_back(0.37 * kPitch, -0.21 * kPitch, depth, 0.5f, 0.0f, 2);
        ComplexPlane plane(grid.width, grid.height);
        AddPointField(points, -1, s, grid, plane);
        int lit = 0;
        for (const Complex& v : plane.data) lit += std::norm(v) > 0.0f;
        EXPECT_EQ(lit, 1) << depth;
        EXPECT_NEAR(Energy(plane), 0.25, 1e-5) << depth;  // float rounding: measured 2.1e-6
        // The nearest pixel centre to (0.37 p, -0.21 p) on a 16-wide grid is column 8, row 8
        // (x = 0.5 p, y = -0.5 p).
        EXPECT_GT(std::norm(plane.data[8 * 16 + 8]), 0.0f) << depth;
        s.amplitude = AmplitudeRule::Paper;
        ComplexPlane paper(grid.width, grid.height);
        AddPointField(points, -1, s, grid, paper);
        if (depth < 3e-6) {
            EXPECT_EQ(Energy(paper), 0.0) << depth;
        }
    }
}

// CoverDisk counts exactly the pixels within the disk (those DiskRowAt gives the kernel):
// against a brute-force test of every pixel of the bounding box for off-grid centres and radii from 0 to 40 pixels, and its 1/R^2 sum
// (exact below kExactInverseR2Pixels, the disk mean above) within 1e-4 of the lattice sum.
TEST(SplatEnergy, CoverDiskCountsThePixelsTheKernelWrites) {
    for (double radius : {0.0, 0.3, 0.71, 1.0, 2.5, 7.3, 19.9, 40.0})
        for (double column : {0.0, 0.25, 0.5, 10.37})
            for (double row : {0.0, 0.5, -3.81}) {
                double count = 0.0, inverseR2 = 0.0;
                const double depth = radius / 0.05 + 0.5;
                for (int j = int(row) - 45; j <= int(row) + 45; ++j)
                    for (int i = int(column) - 45; i <= int(column) + 45; ++i) {
                        const double rho2 = (i - column) * (i - column) + (j - row) * (j - row);
                        if (rho2 > radius * radius) continue;
                        count += 1.0;
                        inverseR2 += 1.0 / std::max(rho2 + depth * depth, 0.25);
                    }
                const DiskCoverage cover = CoverDisk(column, row, radius * radius, depth, true);
                EXPECT_EQ(cover.pixels, count) << radius << " " << column << " " << row;
                if (count == 0.0) continue;
                EXPECT_NEAR(cover.inverseR2 / inverseR2, 1.0, 1e-4) << radius << " " << column << " " << row;
            }
}

// The SIMD pixel count (cover.cpp) is the scalar definition's to the pixel, over centres on and
// off the grid (integers, halves, values a hair beside them) and radii from 0 to 300 pixels.
TEST(SplatEnergy, SimdPixelCountIsTheScalarCount) {
    uint64_t state = 12345;
    auto next = [&state] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1p-53;
    };
    for (int n = 0; n < 4000; ++n) {
        const double radius = n < 100 ? n * 0.5 : 300.0 * next() * next();
        double column = std::floor(2000.0 * next() - 500.0), row = std::floor(1400.0 * next() - 200.0);
        switch (n % 4) {
            case 0: break;
            case 1: column += 0.5, row += 0.5; break;
            case 2: column = std::nextafter(column, 1e9), row = std::nextafter(row, -1e9); break;
            default: column += next(), row += next(); break;
        }
        const double r2 = radius * radius;
        const int j0 = int(std::floor(row - radius)) - 1, j1 = int(std::ceil(row + radius)) + 1;
        EXPECT_EQ(CountDiskPixels(column, row, r2, j0, j1), CountDiskPixelsScalar(column, row, r2, j0, j1))
            << column << " " << row << " " << radius;
    }
}

}  // namespace
}  // namespace holo
