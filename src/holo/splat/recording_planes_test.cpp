// Recording planes inside the depth range (DESIGN.md "Propagation", hologram.wrp): a point
// beyond its plane is recorded as the wave converging onto it, pi + phi - k R, with its segments
// turned by pi. Checked against the double-precision direct sum on both sides of a plane, by
// propagating a converging disk through its focus, and by what a viewer sees: the focused
// points of one set recorded on the paper's plane, a centred plane, two and three planes and
// straight on the SLM. Every layout is an equally valid discretisation of the same point (its
// spherical wave cut to the cone the SLM can carry); they differ by the edge diffraction of
// the cut, which docs/propagation.md "Recording planes" quantifies. Errors measured when
// written are in the comments.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "holo/core/slm.h"
#include "holo/propagate/asm.h"
#include "holo/splat/pointfield.h"
#include "holo/splat/psf.h"

namespace holo {
namespace {

constexpr double kPitch = 4.5e-6;
constexpr double kGreen = 520e-9;
constexpr double kBlue = 450e-9;

PointFieldSettings Settings(double wavelength, AmplitudeRule rule = AmplitudeRule::Energy) {
    PointFieldSettings s;
    s.wavelength = wavelength;
    s.pitch = kPitch;
    s.amplitude = rule;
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

// `count` points with depths uniform in [dLo, dHi], lateral positions over the grid and a
// margin of `margin` pixels beyond the SLM window (the guard band), random phases.
HologramPoints Points(const PlaneGeometry& slm, int count, double dLo, double dHi, int margin, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    HologramPoints points;
    for (int n = 0; n < count; ++n) {
        const double x = (unit(rng) - 0.5) * (slm.width + 2 * margin) * kPitch;
        const double y = (unit(rng) - 0.5) * (slm.height + 2 * margin) * kPitch;
        points.push_back(x, y, dLo + (dHi - dLo) * unit(rng), float(0.5 + unit(rng)),
                         float(6.283185307179586 * unit(rng)), 1);
    }
    return points;
}

TEST(RecordingPlanes, ConvergingAndDivergingDisksMatchTheDirectSum) {
    // Points on both sides of a plane at 0.6 mm, depths 0 to 1.2 mm, some segments hidden; the
    // tiled SIMD kernel against AddPointFieldReference (double, atan2 for the segments).
    // Measured: relative L2 5.6e-7 (energy) and 5.4e-7 (paper), fast trig 1.9e-3.
    const PlaneGeometry grid{160, 128, kPitch};
    HologramPoints points = Points(grid, 300, 0.0, 1.2e-3, 0, 7);
    std::mt19937 rng(3);
    std::vector<uint16_t> masks(points.size());
    for (uint16_t& m : masks) m = uint16_t(rng() | rng());  // about 3 of 4 segments visible
    for (AmplitudeRule rule : {AmplitudeRule::Energy, AmplitudeRule::Paper})
        for (TrigMode trig : {TrigMode::Accurate, TrigMode::Fast}) {
            PointFieldSettings s = Settings(kGreen, rule);
            s.planeDepth = 0.6e-3;
            s.trig = trig;
            ComplexPlane fast(grid.width, grid.height), reference(grid.width, grid.height);
            KernelStats a, b;
            AddPointField(points, -1, s, grid, fast, masks.data(), &a);
            AddPointFieldReference(points, -1, s, grid, reference, masks.data(), &b);
            EXPECT_LT(RelativeL2(fast, reference), trig == TrigMode::Fast ? 5e-3 : 5e-6);
            // The same pixels are written: a converging disk's mask turns with it.
            EXPECT_NEAR(double(a.fragments), double(b.fragments), 1e-4 * double(b.fragments));
        }
}

TEST(RecordingPlanes, ConvergingDiskIsTheConjugateShapeWithItsSegmentsTurned) {
    // One point 0.4 mm beyond the plane against its mirror 0.4 mm before it: the converging
    // disk is exp(j (pi + 2 phi)) times the conjugate of the diverging one, pixel by pixel,
    // and hiding segment s of the converging point hides the diverging disk's segment s + 8.
    const PlaneGeometry grid{96, 96, kPitch};
    HologramPoints before, beyond;
    before.push_back(0.3 * kPitch, -0.2 * kPitch, 0.9e-3, 1.0f, 0.25f, 1);
    beyond.push_back(0.3 * kPitch, -0.2 * kPitch, 0.1e-3, 1.0f, 0.25f, 1);
    PointFieldSettings s = Settings(kGreen);
    s.planeDepth = 0.5e-3;
    const uint16_t hideBeyond = uint16_t(~(1u << 3)), hideBefore = uint16_t(~(1u << 11));
    ComplexPlane a(grid.width, grid.height), b(grid.width, grid.height);
    AddPointField(before, -1, s, grid, a, &hideBefore);
    AddPointField(beyond, -1, s, grid, b, &hideBeyond);
    const std::complex<double> turn = std::polar(1.0, kPi + 2.0 * 0.25);
    double worst = 0.0, peak = 0.0;
    for (std::size_t n = 0; n < a.size(); ++n) {
        const std::complex<double> expect = turn * std::conj(std::complex<double>(a.data[n]));
        worst = std::max(worst, std::abs(std::complex<double>(b.data[n]) - expect));
        peak = std::max(peak, std::abs(std::complex<double>(a.data[n])));
    }
    ASSERT_GT(peak, 0.0);
    EXPECT_LT(worst / peak, 3e-5);  // measured 1.04e-5 (float rounding of the two phases)
}

TEST(RecordingPlanes, ConvergingDiskPropagatedThroughItsFocusBecomesTheDivergingOne) {
    // The independent check of the converging form and its half turn: one point recorded on a
    // plane d in front of it (converging) and on a plane d behind it (diverging); the first,
    // propagated by 2d through the focus, against the second. The two disks are each the
    // spherical wave cut to its cone, so they differ by the edge's diffraction, which falls with
    // the disk's Fresnel number N_F = d tan^2(theta) / lambda: measured phase offset 0.39, 0.23,
    // 0.16, 0.105 rad at N_F = 1.3, 3.2, 6.4, 12.9 (about 0.4 / sqrt(N_F)); without the half
    // turn it would be pi. Correlation |<a, b>| / |a|^2 0.74 to 0.91.
    const PlaneGeometry grid{256, 256, kPitch};
    AsmPropagator propagator;
    const double tanTheta = std::tan(std::asin(kGreen / (2 * kPitch)));
    for (double d : {0.2e-3, 0.5e-3, 1.0e-3, 2e-3}) {
        HologramPoints point;
        point.push_back(0.3 * kPitch, -0.1 * kPitch, 3e-3, 1.0f, 0.3f, 1);
        PointFieldSettings s = Settings(kGreen);
        ComplexPlane behind(grid.width, grid.height), before = behind;
        s.planeDepth = 3e-3 - d;  // between the point and the viewer: diverging
        AddPointField(point, -1, s, grid, behind);
        s.planeDepth = 3e-3 + d;  // between the SLM and the point: converging
        AddPointField(point, -1, s, grid, before);
        const ComplexPlane through = propagator.Propagate(before, kGreen, 2 * d, kPitch, Padding::Linear, grid.width,
                                                          grid.height);
        std::complex<double> dot = 0.0;
        double norm = 0.0;
        for (std::size_t n = 0; n < behind.size(); ++n) {
            dot += std::conj(std::complex<double>(behind.data[n])) * std::complex<double>(through.data[n]);
            norm += std::norm(std::complex<double>(behind.data[n]));
        }
        const double fresnel = d * tanTheta * tanTheta / kGreen;
        EXPECT_LT(std::abs(std::arg(dot)), 0.6 / std::sqrt(fresnel)) << d;
        EXPECT_GT(std::abs(dot) / norm, 0.7) << d;
    }
}

// The SLM field of `points` recorded on the planes `depths` (each point on its nearest), each
// plane propagated by -(z_w - depth) with the linear padding and summed; depth == z_w: splatted
// straight onto the SLM grid.
ComplexPlane SlmField(const HologramPoints& points, const std::vector<double>& depths, double zw,
                      const PlaneGeometry& slm, int guard, double wavelength) {
    static AsmPropagator propagator;
    const PlaneGeometry wrp{slm.width + 2 * guard, slm.height + 2 * guard, kPitch};
    ComplexPlane sum(slm.width, slm.height);
    for (std::size_t k = 0; k < depths.size(); ++k) {
        HologramPoints slab;
        for (std::size_t i = 0; i < points.size(); ++i) {
            std::size_t nearest = 0;
            for (std::size_t m = 1; m < depths.size(); ++m)
                if (std::abs(points.depth[i] - depths[m]) < std::abs(points.depth[i] - depths[nearest])) nearest = m;
            if (nearest == k) slab.append(points, i, i + 1);
        }
        PointFieldSettings s = Settings(wavelength);
        s.planeDepth = depths[k];
        ComplexPlane out;
        if (depths[k] == zw) {
            out = ComplexPlane(slm.width, slm.height);
            AddPointField(slab, -1, s, slm, out);
        } else {
            ComplexPlane plane(wrp.width, wrp.height);
            AddPointField(slab, -1, s, wrp, plane);
            out = propagator.Propagate(plane, wavelength, -(zw - depths[k]), kPitch, Padding::Linear, slm.width,
                                       slm.height);
        }
        for (std::size_t n = 0; n < sum.size(); ++n) sum.data[n] += out.data[n];
    }
    return sum;
}

TEST(RecordingPlanes, EveryLayoutFocusesEachPointAsThePapersPlaneDoes) {
    // What a viewer sees. Two rows of points, one at d' = 0.6 mm and one at 1.4 mm (z_w = 2 mm),
    // 24 pixels apart, some in the guard band; recorded on the paper's plane, a centred plane,
    // two and three planes (points on both sides of each) and straight on the SLM; each row
    // reconstructed at its focus. Every point's focused peak against the paper's plane's:
    // tolerance 20%, measured 0.86 to 1.06 (the layouts differ by the disks' edge
    // diffraction, see above); the SLM fields' energies within 2.5% (measured 1.0 to 1.3%).
    const double zw = 2e-3;
    const PlaneGeometry slm{160, 96, kPitch};
    const int guard = 30;
    AsmPropagator propagator;
    HologramPoints points;
    for (int row = 0; row < 2; ++row)
        for (int n = 0; n < 7; ++n)
            points.push_back((n - 3) * 24.0 * kPitch, (row ? 20.0 : -20.0) * kPitch + 0.3 * kPitch * n,
                             row ? 1.4e-3 : 0.6e-3, 1.0f, float(0.7 * n + row), 1);
    const std::vector<std::vector<double>> layouts{{0.9e-3}, {0.4e-3, 1.6e-3}, {0.3e-3, 1.0e-3, 1.7e-3}, {zw}};
    const ComplexPlane paper = SlmField(points, {0.0}, zw, slm, guard, kGreen);
    auto peaks = [&](const ComplexPlane& field) {
        std::vector<double> out;
        for (int row = 0; row < 2; ++row) {
            const ComplexPlane focus = propagator.Propagate(field, kGreen, zw - (row ? 1.4e-3 : 0.6e-3), kPitch,
                                                            Padding::Linear, slm.width, slm.height);
            for (int n = 0; n < 7; ++n) {
                const int i = int(std::lround(slm.ColumnOf(points.x[std::size_t(row * 7 + n)])));
                const int j = int(std::lround(slm.RowOf(points.y[std::size_t(row * 7 + n)])));
                double peak = 0.0;
                for (int dj = -2; dj <= 2; ++dj)
                    for (int di = -2; di <= 2; ++di)
                        peak = std::max(peak, double(std::norm(focus.data[std::size_t(j + dj) * slm.width + i + di])));
                out.push_back(peak);
            }
        }
        return out;
    };
    auto energy = [](const ComplexPlane& f) {
        double e = 0.0;
        for (const Complex& v : f.data) e += std::norm(v);
        return e;
    };
    const std::vector<double> reference = peaks(paper);
    for (const std::vector<double>& depths : layouts) {
        const ComplexPlane field = SlmField(points, depths, zw, slm, guard, kGreen);
        const std::vector<double> got = peaks(field);
        double lo = 1e9, hi = 0.0;
        for (std::size_t n = 0; n < got.size(); ++n) {
            lo = std::min(lo, got[n] / reference[n]);
            hi = std::max(hi, got[n] / reference[n]);
        }
        EXPECT_GT(lo, 0.8) << depths.size() << " planes";
        EXPECT_LT(hi, 1.2) << depths.size() << " planes";
        EXPECT_NEAR(energy(field) / energy(paper), 1.0, 0.025) << depths.size() << " planes";
        std::printf("%zu plane(s) from %.2f mm: focused peaks %.3f to %.3f of the paper plane's, energy %.4f\n",
                    depths.size(), depths[0] * 1e3, lo, hi, energy(field) / energy(paper));
    }
}

}  // namespace
}  // namespace holo
