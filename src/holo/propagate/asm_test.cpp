#include "holo/propagate/asm.h"

#include <fftw3.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/core/slm.h"
#include "holo/io/test_support.h"
#include "holo/pipeline/hologram.h"
#include "holo/propagate/transfer_cache.h"
#include "holo/propagate/transfer_fill.h"
#include "holo/util/error.h"

namespace holo {
namespace {

using cd = std::complex<double>;

constexpr double kGreen = 520e-9;

double RelativeL2(const ComplexPlane& a, const std::vector<cd>& reference) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < reference.size(); ++i) {
        num += std::norm(cd(a.data[i]) - reference[i]);
        den += std::norm(reference[i]);
    }
    return std::sqrt(num / den);
}

double RelativeL2(const ComplexPlane& a, const ComplexPlane& b) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < b.size(); ++i) {
        num += std::norm(cd(a.data[i]) - cd(b.data[i]));
        den += std::norm(cd(b.data[i]));
    }
    return std::sqrt(num / den);
}

double Energy(const ComplexPlane& a) {
    double e = 0.0;
    for (const Complex& v : a.data) e += std::norm(cd(v));
    return e;
}

// exp(-rho^2 / w0^2) centred at (x0, y0) (metres) on the centred grid; zero beyond 6 w0.
ComplexPlane Gaussian(int width, int height, double pitch, double waist, double x0 = 0.0, double y0 = 0.0,
                      double fx = 0.0, double fy = 0.0) {
    PlaneGeometry g{width, height, pitch};
    ComplexPlane field(width, height);
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            double x = g.PixelX(i), y = g.PixelY(j);
            double r2 = ((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (waist * waist);
            if (r2 > 36.0) continue;
            cd v = std::exp(-r2) * std::exp(cd(0.0, kTwoPi * (fx * x + fy * y)));
            field(i, j) = Complex(float(v.real()), float(v.imag()));
        }
    return field;
}

// Rayleigh-Sommerfeld (first kind) by direct summation in double precision, with the
// exp(+j k r) convention: U(x, y, z) = integral of U0 h over the source plane with
//     h = (z / (2 pi r^2)) (1 / r - j k) exp(j k r),
// which is -(1/2pi) d/dz (exp(j k r) / r); for k r >> 1 it is the familiar
// (1 / (j lambda)) (z / r) exp(j k r) / r, the Huygens-Fresnel wavelet. The source is the
// continuous Gaussian exp(-rho^2 / w0^2), integrated by the midpoint rule on a grid `subsample`
// times finer than the pixels (so that h, whose local frequency is sin(theta) / lambda, stays
// sampled at the angles the compared region sees), cut at 5 w0 (exp(-25)). Output at the pixel
// centres of the central `region` x `region` window of the n x n grid at distance z.
std::vector<cd> RayleighSommerfeld(int n, int region, double pitch, double waist, double wavelength, double z,
                                   int subsample) {
    PlaneGeometry g{n, n, pitch};
    double k = kTwoPi / wavelength;
    double step = pitch / subsample, cut = 5.0 * waist;
    struct Sample {
        double x, y, u;
    };
    std::vector<Sample> samples;
    int m = int(std::ceil(cut / step));
    for (int b = -m; b <= m; ++b)
        for (int a = -m; a <= m; ++a) {
            // Midpoints of the fine cells, symmetric about the origin.
            double x = (a + 0.5) * step, y = (b + 0.5) * step;
            double r2 = (x * x + y * y) / (waist * waist);
            if (r2 <= 25.0) samples.push_back({x, y, std::exp(-r2) * step * step});
        }
    std::vector<cd> out;
    int first = (n - region) / 2;
    for (int j = first; j < first + region; ++j)
        for (int i = first; i < first + region; ++i) {
            double x = g.PixelX(i), y = g.PixelY(j);
            cd sum = 0.0;
            for (const Sample& s : samples) {
                double r2 = (x - s.x) * (x - s.x) + (y - s.y) * (y - s.y) + z * z;
                double r = std::sqrt(r2);
                double c = std::cos(k * r), sn = std::sin(k * r);
                // (1/r - j k)(cos + j sin)
                sum += s.u * (z / (kTwoPi * r2)) * cd(c / r + k * sn, sn / r - k * c);
            }
            out.push_back(sum);
        }
    return out;
}

ComplexPlane Central(const ComplexPlane& a, int region) {
    int first = (a.width - region) / 2;
    return CropWindow(a, first, first, region, region);
}

TEST(AsmFftSize, SmallestSevenSmooth) {
    EXPECT_EQ(FftFriendlySize(1), 1);
    EXPECT_EQ(FftFriendlySize(11), 12);
    EXPECT_EQ(FftFriendlySize(13), 14);
    EXPECT_EQ(FftFriendlySize(17), 18);
    EXPECT_EQ(FftFriendlySize(97), 98);
    EXPECT_EQ(FftFriendlySize(2236), 2240);  // 2^6 5 7: 1920 + 2 * 158
    EXPECT_EQ(FftFriendlySize(1396), 1400);  // 2^3 5^2 7: 1080 + 2 * 158
    EXPECT_EQ(FftFriendlySize(2048), 2048);
    for (int n = 2; n < 3000; ++n) {
        int m = FftFriendlySize(n);
        ASSERT_GE(m, n);
        int r = m;
        for (int f : {2, 3, 5, 7})
            while (r % f == 0) r /= f;
        ASSERT_EQ(r, 1) << n;
        if (m > n) {
            ASSERT_EQ(FftFriendlySize(n + 1), m);  // no smaller smooth size in between
        }
    }
}

TEST(AsmBandLimit, MatchesMatsushimaFormula) {
    // u_lim = 1 / (lambda sqrt((2 du z)^2 + 1)); no limit at z = 0; symmetric in z.
    double du = 1.0 / (128 * 4e-6);
    EXPECT_DOUBLE_EQ(BandLimitFrequency(kGreen, 0.0, du), 1.0 / kGreen);
    double z = 0.05;
    double expected = 1.0 / (kGreen * std::sqrt(std::pow(2 * du * z, 2) + 1.0));
    EXPECT_DOUBLE_EQ(BandLimitFrequency(kGreen, z, du), expected);
    EXPECT_DOUBLE_EQ(BandLimitFrequency(kGreen, -z, du), expected);
    // The transfer function vanishes just outside the limit, has unit modulus inside.
    EXPECT_EQ(TransferValue(expected * 1.001, 0.0, kGreen, z, 4e-6, expected, expected, nullptr), cd(0.0));
    EXPECT_NEAR(std::abs(TransferValue(expected * 0.999, 0.0, kGreen, z, 4e-6, expected, expected, nullptr)),
                1.0, 1e-12);
    // Evanescent waves are removed.
    double inf = std::numeric_limits<double>::infinity();
    EXPECT_EQ(TransferValue(0.8 / kGreen, 0.8 / kGreen, kGreen, z, 1e-7, inf, inf, nullptr), cd(0.0));
}

// The ASM against a direct Rayleigh-Sommerfeld integral, for a Gaussian of waist 2 px (its
// spectrum is 5e-5 of its peak at the grid's Nyquist frequency, so the pixel samples stand for
// the continuous source), on a 128 x 128 grid at 4 um, 520 nm, zero padded to 256 x 256
// (Padding::Double), compared on the central 32 x 32 pixels. Measured relative L2 errors
// (band-limited / plain ASM):
//     z = 0.2 mm  1.6e-5 / 1.6e-5     z = 1 mm  2.3e-5 / 2.3e-5     z = 5 mm  1.7e-7 / 1.7e-7
//     z = 10 mm   1.6e-4 / 1.6e-7     z = 50 mm 1.25e-1 / 8.1e-1
// Up to 10 mm both agree with RS to float precision (the 1e-5 near the source is the float
// field's rounding). At 50 mm the transfer function is undersampled beyond
// sin(theta) = lambda u_lim = 0.010 while the beam spreads with 1/e angle 0.021: the plain ASM
// wraps that half of the spectrum back over the window (error 0.81), the band limit drops it
// (0.125: what is left is the light that leaves the 1 mm padded window, which no grid of that
// size can hold, and the ringing of the cut). Between the two, at 10-20 mm, the plain ASM's
// wrapped light still falls outside the compared region and it is the more accurate one there.
TEST(AsmPropagate, MatchesRayleighSommerfeld) {
    const int n = 128, region = 32;
    const double pitch = 4e-6, waist = 2 * pitch;
    ComplexPlane source = Gaussian(n, n, pitch, waist);  // the pixel samples the ASM propagates
    AsmPropagator& asmp = SharedPropagator();
    struct Case {
        double z, toleranceLimited;
    };
    for (Case c :
         {Case{0.2e-3, 1e-4}, Case{1e-3, 1e-4}, Case{5e-3, 1e-4}, Case{10e-3, 1e-3}, Case{50e-3, 0.2}}) {
        // The largest sin(theta) from the source (radius 3 w0 holds all but 1e-4 of it) to the
        // region's corner sets how finely RS must sample the source.
        double reach = (region / 2) * std::sqrt(2.0) * pitch + 3 * waist;
        double sinTheta = reach / std::hypot(reach, c.z);
        int subsample = std::max(1, int(std::ceil(sinTheta / (kGreen / (2 * pitch)))));
        std::vector<cd> reference = RayleighSommerfeld(n, region, pitch, waist, kGreen, c.z, subsample);
        ComplexPlane limited =
            Central(asmp.Propagate(source, kGreen, c.z, pitch, Padding::Double, n, n), region);
        ComplexPlane plain = Central(
            asmp.Propagate(source, kGreen, c.z, pitch, Padding::Double, n, n, nullptr, BandLimit::Off),
            region);
        double errorLimited = RelativeL2(limited, reference), errorPlain = RelativeL2(plain, reference);
        EXPECT_LT(errorLimited, c.toleranceLimited) << "z = " << c.z;
        if (c.z > 20e-3) {
            EXPECT_GT(errorPlain, 4.0 * errorLimited) << "z = " << c.z;
        }
        std::printf("    z = %g mm: band-limited %.2e, plain %.2e\n", c.z * 1e3, errorLimited, errorPlain);
    }
}

// A band-limited field: a random field through a centred pupil of radius 0.9 at z = 0, so
// its spectrum lies inside the circle |f| <= 0.9 / (2p) and inside every band limit used below.
ComplexPlane BandLimitedRandomField(int width, int height, double pitch, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> normal;
    ComplexPlane field(width, height);
    for (Complex& v : field.data) v = Complex(normal(rng), normal(rng));
    Pupil pupil{0.0, 0.0, 0.9};
    SharedPropagator().PropagateInPlace(field, kGreen, 0.0, pitch, &pupil);
    return field;
}

// +z then -z: H(-z) = conj(H(z)) with |H| = 1 on the pass band, so a field inside the band
// comes back. Measured relative L2 error 3.0e-7 (float FFTs of a 96 x 80 grid, estimated plans); tolerance 1e-5.
// At z = 8 mm the band limit of this grid (sin(theta) = lambda u_lim = 0.027 in x, 0.023 in y,
// below the field's 0.052) cuts the field: what lay outside the band does not come back. The
// random field's energy is spread evenly over its bins, so the expected loss is the fraction of
// its bins outside the band-limit rectangle, 0.715 here; measured 0.725 (tolerance 0.04, a few
// times the spread of a 2000-bin random field's energy).
TEST(AsmPropagate, ForwardThenBackwardReturnsTheField) {
    const double pitch = 4.5e-6;
    ComplexPlane original = BandLimitedRandomField(96, 80, pitch, 7);
    ComplexPlane field = original;
    AsmPropagator& asmp = SharedPropagator();
    asmp.PropagateInPlace(field, kGreen, 1e-3, pitch);
    EXPECT_GT(RelativeL2(field, original), 0.5);  // it did move
    asmp.PropagateInPlace(field, kGreen, -1e-3, pitch);
    double error = RelativeL2(field, original);
    std::printf("    round trip 1 mm: relative L2 %.2e\n", error);
    EXPECT_LT(error, 1e-5);

    field = original;
    asmp.PropagateInPlace(field, kGreen, 8e-3, pitch);
    asmp.PropagateInPlace(field, kGreen, -8e-3, pitch);
    double lost = 1.0 - Energy(field) / Energy(original);
    std::printf("    round trip 8 mm: relative L2 %.2e, energy lost %.3f\n", RelativeL2(field, original),
                lost);
    double uLimit = BandLimitFrequency(kGreen, 8e-3, 1.0 / (96 * pitch));
    double vLimit = BandLimitFrequency(kGreen, 8e-3, 1.0 / (80 * pitch));
    Pupil band{0.0, 0.0, 0.9};
    int inside = 0, kept = 0;
    for (int ky = 0; ky < 80; ++ky)
        for (int kx = 0; kx < 96; ++kx) {
            double fx = BinFrequency(kx, 96, pitch), fy = BinFrequency(ky, 80, pitch);
            if (!PupilPasses(band, fx, fy, pitch)) continue;
            ++inside;
            kept += std::abs(fx) <= uLimit && std::abs(fy) <= vLimit;
        }
    double expectedLoss = 1.0 - double(kept) / inside;
    std::printf("    expected loss %.3f\n", expectedLoss);
    EXPECT_NEAR(lost, expectedLoss, 0.04);
}

// Parseval: |H| = 1 on the pass band and the unitary FFT pair conserves sum |U|^2 for a field
// inside the band. Tolerance 1e-5: float FFT rounding is ~1e-7 per value, |H| is 1 to 6e-8.
// Measured |1 - E_out / E_in| = 1.5e-7 for 1 mm and for -4 mm (estimated plans).
TEST(AsmPropagate, ConservesEnergyOfABandLimitedField) {
    const double pitch = 4.5e-6;
    ComplexPlane field = BandLimitedRandomField(128, 128, pitch, 11);
    double before = Energy(field);
    AsmPropagator& asmp = SharedPropagator();
    for (double z : {1e-3, -4e-3}) {
        ComplexPlane moved = field;
        asmp.PropagateInPlace(moved, kGreen, z, pitch);
        double change = std::abs(1.0 - Energy(moved) / before);
        std::printf("    z = %g mm: |1 - E_out / E_in| = %.1e\n", z * 1e3, change);
        EXPECT_LT(change, 1e-5);
    }
}

// A tilted beam walks along its ray: a Gaussian with carrier exp(j 2 pi (fx x + fy y)) moves by
// z lambda f / sqrt(1 - lambda^2 |f|^2) in x and y. This checks the sign conventions: light
// with +fx goes to +x, +fy to +y (smaller rows), and -z walks it back. Its intensity centroid
// is compared: measured within 0.0003 px of the ray; tolerance 0.05 px.
TEST(AsmPropagate, TiltedBeamWalksAlongItsRay) {
    const double pitch = 4.5e-6, waist = 4 * pitch;
    const int width = 96, height = 96;
    const double fMax = 0.5 / pitch, fx = 0.5 * fMax, fy = -0.25 * fMax;
    const double x0 = 3.5 * pitch, y0 = -2.0 * pitch;
    ComplexPlane field = Gaussian(width, height, pitch, waist, x0, y0, fx, fy);
    PlaneGeometry g{width, height, pitch};
    for (double z : {1e-3, -1e-3}) {
        ComplexPlane moved =
            SharedPropagator().Propagate(field, kGreen, z, pitch, Padding::Guard, width, height);
        double sum = 0.0, sx = 0.0, sy = 0.0;
        for (int j = 0; j < height; ++j)
            for (int i = 0; i < width; ++i) {
                double w = std::norm(moved(i, j));
                sum += w, sx += w * g.PixelX(i), sy += w * g.PixelY(j);
            }
        double cosine = std::sqrt(1.0 - kGreen * kGreen * (fx * fx + fy * fy));
        double expectedX = x0 + z * kGreen * fx / cosine, expectedY = y0 + z * kGreen * fy / cosine;
        std::printf("    z = %g mm: centroid off by (%.4f, %.4f) px\n", z * 1e3,
                    (sx / sum - expectedX) / pitch, (sy / sum - expectedY) / pitch);
        EXPECT_NEAR(sx / sum, expectedX, 0.05 * pitch);
        EXPECT_NEAR(sy / sum, expectedY, 0.05 * pitch);
    }
}

// A plane wave exp(j 2 pi (fx x + fy y)) on a grid frequency is one FFT bin, so the periodic
// ASM gives exactly exp(j 2 pi z w) times it, or zero when the pupil blocks it.
double PlaneWaveThroughPupil(double fxUnits, double fyUnits, const Pupil& pupil,
                             double* phaseError = nullptr) {
    const int n = 64;
    const double pitch = 4.5e-6, z = 1e-3, fMax = 0.5 / pitch;
    // Snap to the grid's frequencies (bins of 1 / (n p) = fMax / 32).
    double fx = std::round(fxUnits * n / 2) / (n / 2) * fMax,
           fy = std::round(fyUnits * n / 2) / (n / 2) * fMax;
    PlaneGeometry g{n, n, pitch};
    ComplexPlane field(n, n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            cd v = std::exp(cd(0.0, kTwoPi * (fx * g.PixelX(i) + fy * g.PixelY(j))));
            field(i, j) = Complex(float(v.real()), float(v.imag()));
        }
    ComplexPlane input = field;
    SharedPropagator().PropagateInPlace(field, kGreen, z, pitch, &pupil);
    double w = std::sqrt(1.0 / (kGreen * kGreen) - fx * fx - fy * fy);
    cd h = std::exp(cd(0.0, kTwoPi * z * w));
    double amplitude = 0.0, error = 0.0;
    for (std::size_t i = 0; i < field.size(); ++i) {
        amplitude += std::abs(cd(field.data[i]));
        error = std::max(error, std::abs(cd(field.data[i]) - h * cd(input.data[i])));
    }
    if (phaseError) *phaseError = error;
    return amplitude / double(field.size());
}

// The pupil (0.7, 0, 0.3) passes fx = 0.69 fMax (inside), not -0.69 fMax, 0, or 0.69 fMax
// tilted by fy = 0.5 fMax (outside); (0, 0.7, 0.3) passes fy = +0.69 fMax (up), not -0.69.
// Passed waves equal exp(j 2 pi z w) times the input within 2e-6 (measured 7e-8); blocked
// ones are zero within 1e-6 (measured mean |U| 2e-8).
TEST(AsmPupil, OffAxisPupilPassesOnlyWavesInside) {
    Pupil right{0.7, 0.0, 0.3}, up{0.0, 0.7, 0.3};
    double error = 0.0;
    EXPECT_NEAR(PlaneWaveThroughPupil(0.7, 0.0, right, &error), 1.0, 1e-5);
    EXPECT_LT(error, 2e-6);
    std::printf("    passed wave: max |U - H U0| = %.1e\n", error);
    EXPECT_LT(PlaneWaveThroughPupil(-0.7, 0.0, right), 1e-6);
    EXPECT_LT(PlaneWaveThroughPupil(0.0, 0.0, right), 1e-6);
    EXPECT_LT(PlaneWaveThroughPupil(0.7, 0.5, right), 1e-6);
    EXPECT_NEAR(PlaneWaveThroughPupil(0.0, 0.7, up, &error), 1.0, 1e-5);
    EXPECT_LT(error, 2e-6);
    double blocked = PlaneWaveThroughPupil(0.0, -0.7, up);
    std::printf("    blocked wave: mean |U| = %.1e\n", blocked);
    EXPECT_LT(blocked, 1e-6);
}

// A centred pupil of radius 1 passes the whole circular band: for a field inside it (radius
// 0.9) propagation with and without it agree to float rounding (measured relative L2 1.4e-7;
// tolerance 1e-6).
TEST(AsmPupil, FullPupilChangesNothingForABandLimitedField) {
    const double pitch = 4.5e-6;
    ComplexPlane field = BandLimitedRandomField(80, 72, pitch, 3);
    ComplexPlane with = field, without = field;
    Pupil full{0.0, 0.0, 1.0};
    SharedPropagator().PropagateInPlace(with, kGreen, 2e-3, pitch, &full);
    SharedPropagator().PropagateInPlace(without, kGreen, 2e-3, pitch);
    double difference = RelativeL2(with, without);
    std::printf("    relative difference %.1e\n", difference);
    EXPECT_LT(difference, 1e-6);
}

TEST(AsmPupil, RejectsBadRadius) {
    ComplexPlane field(8, 8);
    Pupil bad{0.0, 0.0, 0.0};
    EXPECT_THROW(SharedPropagator().PropagateInPlace(field, kGreen, 1e-3, 4.5e-6, &bad), InputError);
    EXPECT_THROW(SharedPropagator().PropagateInPlace(field, -kGreen, 1e-3, 4.5e-6), InputError);
    EXPECT_THROW(SharedPropagator().PropagateInPlace(field, kGreen, 1e-3, 0.0), InputError);
    // The guard band needs the grating angle: lambda >= 2p has none.
    EXPECT_THROW(SharedPropagator().Propagate(field, 10e-6, 1e-3, 4.5e-6, Padding::Guard, 8, 8), InputError);
}

// Padded propagation keeps pixel centres where PlaneGeometry puts them. With z = 0 the
// transfer function is 1, so the output window is a copy of the input at the right offset.
TEST(AsmPadding, WindowsKeepPixelCentres) {
    const double pitch = 4.5e-6;
    ComplexPlane in(7, 6);
    for (int j = 0; j < in.height; ++j)
        for (int i = 0; i < in.width; ++i) in(i, j) = Complex(float(1 + i), float(1 + j));
    PlaneGeometry gin{in.width, in.height, pitch};
    auto check = [&](int outW, int outH, int shiftX, int shiftY) {
        ComplexPlane out = SharedPropagator().Propagate(in, kGreen, 0.0, pitch, Padding::Guard, outW, outH);
        for (int j = 0; j < outH; ++j)
            for (int i = 0; i < outW; ++i) {
                int si = i + shiftX, sj = j + shiftY;
                Complex expected =
                    si >= 0 && si < in.width && sj >= 0 && sj < in.height ? in(si, sj) : Complex(0.0f);
                ASSERT_NEAR(out(i, j).real(), expected.real(), 1e-5)
                    << outW << "x" << outH << " " << i << "," << j;
                ASSERT_NEAR(out(i, j).imag(), expected.imag(), 1e-5)
                    << outW << "x" << outH << " " << i << "," << j;
            }
    };
    // Even size differences: exact, out pixel (i, j) is in pixel (i + s, j + s) at the same place.
    PlaneGeometry g53{5, 4, pitch};
    EXPECT_DOUBLE_EQ(g53.PixelX(0), gin.PixelX(1));
    EXPECT_DOUBLE_EQ(g53.PixelY(0), gin.PixelY(1));
    check(5, 4, 1, 1);
    check(9, 8, -1, -1);
    check(7, 6, 0, 0);
    // Odd differences round down: out pixel centres sit half a pixel towards -x and +y.
    check(4, 3, 1, 1);
    check(8, 7, -1, -1);
    // Double and linear padding too (at z = 0 the refined kernel is a discrete delta as well).
    ComplexPlane doubled = SharedPropagator().Propagate(in, kGreen, 0.0, pitch, Padding::Double, 5, 4);
    EXPECT_NEAR(doubled(0, 0).real(), in(1, 1).real(), 1e-5);
    ComplexPlane linear = SharedPropagator().Propagate(in, kGreen, 0.0, pitch, Padding::Linear, 5, 4);
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 5; ++i) {
            EXPECT_NEAR(linear(i, j).real(), in(i + 1, j + 1).real(), 1e-5) << i << "," << j;
            EXPECT_NEAR(linear(i, j).imag(), in(i + 1, j + 1).imag(), 1e-5) << i << "," << j;
        }
}

TEST(AsmPadding, LayoutSizes) {
    const double pitch = 4.5e-6, z = 0.01;
    SlmSpec slm;                          // 1920 x 1080 at 4.5 um
    int guard = GuardBandPixels(slm, z);  // red's, the widest
    EXPECT_EQ(guard, 158);
    EXPECT_EQ(GuardPixels(slm.wavelengths[0], z, pitch), guard);
    PaddedLayout l = ChoosePaddedLayout(1920, 1080, 1920, 1080, slm.wavelengths[0], z, pitch, Padding::Guard);
    EXPECT_EQ(l.gridWidth, 2240);
    EXPECT_EQ(l.gridHeight, 1400);
    EXPECT_EQ(l.inX, 160);
    EXPECT_EQ(l.inY, 160);
    EXPECT_EQ(l.outX, 160);
    EXPECT_GE(l.inX, guard);
    EXPECT_GE(l.gridWidth - 1920 - l.inX, guard);
    PaddedLayout d =
        ChoosePaddedLayout(1920, 1080, 1920, 1080, slm.wavelengths[0], z, pitch, Padding::Double);
    EXPECT_EQ(d.gridWidth, 3840);
    EXPECT_EQ(d.gridHeight, 2160);
    // Linear: the 2240 x 1400 WRP into the SLM window, in + out - 1 = 4159 x 2479, rounded up.
    PaddedLayout lin = ChoosePaddedLayout(2240, 1400, 1920, 1080, slm.wavelengths[0], z, pitch, Padding::Linear);
    EXPECT_EQ(lin.gridWidth, 4200);
    EXPECT_EQ(lin.gridHeight, 2500);
    EXPECT_EQ(lin.outX - lin.inX, 160);
    EXPECT_EQ(lin.outY - lin.inY, 160);
}

// ---- Accuracy against a converged reference (docs/propagation.md "Accuracy") ----

// A WRP as the pipeline makes it: the SLM grid plus the guard band of the reddest channel,
// FFT-friendly with an even difference to the SLM, filled with point disks (spherical waves
// exp(+j k R) of random phase out to d' tan(theta), d' up to z_w) centred anywhere inside the
// guard band, so that the disks near its edge send light towards the SLM's far side.
struct AccuracySetup {
    int slmWidth, slmHeight;
    double z;  // z_w
};

int FriendlyEvenDifference(int n, int base) {
    int m = FftFriendlySize(n);
    while ((m - base) % 2 != 0) m = FftFriendlySize(m + 1);
    return m;
}

ComplexPlane PointDiskWrp(const AccuracySetup& setup, double wavelength, double pitch, uint32_t seed) {
    SlmSpec slm;
    slm.width = setup.slmWidth;
    slm.height = setup.slmHeight;
    slm.pitch = pitch;
    int guard = GuardBandPixels(slm, setup.z);
    int extentW = setup.slmWidth + 2 * guard, extentH = setup.slmHeight + 2 * guard;
    PlaneGeometry g{FriendlyEvenDifference(extentW, setup.slmWidth),
                    FriendlyEvenDifference(extentH, setup.slmHeight), pitch};
    ComplexPlane wrp(g.width, g.height);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double tanTheta = std::tan(std::asin(wavelength / (2.0 * pitch)));
    double k = kTwoPi / wavelength;
    for (int n = 0; n < 60; ++n) {
        double d = 0.2e-3 + unit(rng) * (setup.z - 0.2e-3);
        double cx = (unit(rng) - 0.5) * (extentW - 1) * pitch, cy = (unit(rng) - 0.5) * (extentH - 1) * pitch;
        double phase = kTwoPi * unit(rng), rho2 = d * tanTheta * d * tanTheta;
        for (int j = 0; j < g.height; ++j)
            for (int i = 0; i < g.width; ++i) {
                double x = g.PixelX(i) - cx, y = g.PixelY(j) - cy, r2 = x * x + y * y;
                if (r2 > rho2) continue;
                wrp(i, j) += Complex(std::polar(1.0, k * std::sqrt(r2 + d * d) + phase));
            }
    }
    return wrp;
}

// The SLM window of the WRP propagated by -z_w on a grid of `gridW` x `gridH` (the WRP centred
// in it) with the plain grid-sampled transfer function: the pipeline's "guard" and "2x", and
// with a large grid the converged reference.
ComplexPlane PaddedWindow(const ComplexPlane& wrp, int slmW, int slmH, double wavelength, double z, double pitch,
                          int gridW, int gridH) {
    ComplexPlane grid(gridW, gridH);
    int x0 = (gridW - wrp.width) / 2, y0 = (gridH - wrp.height) / 2;
    EmbedWindow(wrp, grid, x0, y0);
    SharedPropagator().PropagateInPlace(grid, wavelength, -z, pitch);
    return CropWindow(grid, x0 + (wrp.width - slmW) / 2, y0 + (wrp.height - slmH) / 2, slmW, slmH);
}

struct PaddingErrors {
    double guard = 0.0, doubled = 0.0, linear = 0.0, linearGridSampled = 0.0;
    double four = 0.0, six = 0.0;  // 4x and 6x padded references against 8x: convergence
};

// Each choice against the band-limited ASM on a grid `refPad` times the WRP (converged).
PaddingErrors MeasurePadding(const AccuracySetup& setup, double wavelength, int refPad, bool convergence) {
    const double pitch = 4.5e-6;
    ComplexPlane wrp = PointDiskWrp(setup, wavelength, pitch, 7);
    int sw = setup.slmWidth, sh = setup.slmHeight;
    auto padded = [&](int factor) {
        return PaddedWindow(wrp, sw, sh, wavelength, setup.z, pitch,
                            FriendlyEvenDifference(factor * wrp.width, wrp.width),
                            FriendlyEvenDifference(factor * wrp.height, wrp.height));
    };
    ComplexPlane reference = padded(refPad);
    PaddingErrors e;
    e.guard = RelativeL2(PaddedWindow(wrp, sw, sh, wavelength, setup.z, pitch, wrp.width, wrp.height), reference);
    // ChooseWrpLayout's "2x": the WRP grid grown to twice the SLM, propagated in place.
    e.doubled = RelativeL2(PaddedWindow(wrp, sw, sh, wavelength, setup.z, pitch,
                                        FriendlyEvenDifference(std::max(wrp.width, 2 * sw), sw),
                                        FriendlyEvenDifference(std::max(wrp.height, 2 * sh), sh)),
                           reference);
    e.linear = RelativeL2(SharedPropagator().Propagate(wrp, wavelength, -setup.z, pitch, Padding::Linear, sw, sh),
                          reference);
    PaddedLayout lin =
        ChoosePaddedLayout(wrp.width, wrp.height, sw, sh, wavelength, setup.z, pitch, Padding::Linear);
    e.linearGridSampled =
        RelativeL2(PaddedWindow(wrp, sw, sh, wavelength, setup.z, pitch, lin.gridWidth, lin.gridHeight), reference);
    if (convergence) {
        e.four = RelativeL2(padded(4), reference);
        e.six = RelativeL2(padded(6), reference);
    }
    return e;
}

// The setup of issue 10 item 5: 256 x 192 at 4.5 um, z_w = 4 mm, disks all over the guard band,
// against the same band-limited ASM on a grid 6 times the WRP (4x is 3e-4 from 8x, 6x 8e-5).
// Measured (638 / 520 / 450 nm):
//   "linear" (default, 640 x 512)  4.2e-4 / 3.5e-4 / 3.2e-4   tolerance 2e-3 (issue 10)
//   "guard" (384 x 320)            1.18e-2 / 8.2e-3 / 7.1e-3  bound 1.6e-2 (docs)
//   "2x" (512 x 384)               4.7e-3 / 3.9e-3 / 3.6e-3   bound 7e-3 (docs)
// The pipeline's own WRP -> SLM step with the default options gives the same as "linear" here.
TEST(AsmAccuracy, DefaultPaddingMatchesConvergedReference) {
    const AccuracySetup setup{256, 192, 4e-3};
    const double pitch = 4.5e-6;
    RunOptions options;
    EXPECT_EQ(options.propagate.padding, Padding::Linear);
    options.slm.width = setup.slmWidth;
    options.slm.height = setup.slmHeight;
    options.slm.pitch = pitch;
    options.hologram.wrpDistance = setup.z;
    WrpLayout layout = ChooseWrpLayout(options);
    for (int c = 0; c < kChannels; ++c) {
        double wavelength = options.slm.wavelengths[c];
        PaddingErrors e = MeasurePadding(setup, wavelength, 6, false);
        std::printf("[ AsmAccuracy ] %.0f nm: guard %.2e, 2x %.2e, linear %.2e\n", wavelength * 1e9, e.guard,
                    e.doubled, e.linear);
        EXPECT_LT(e.linear, 2e-3) << c;
        // The documented bounds of the faster choices (docs/propagation.md "Accuracy").
        EXPECT_LT(e.guard, 1.6e-2) << c;
        EXPECT_LT(e.doubled, 7e-3) << c;

        ComplexPlane wrp = PointDiskWrp(setup, wavelength, pitch, 7);
        ASSERT_EQ(wrp.width, layout.grid.width);
        ASSERT_EQ(wrp.height, layout.grid.height);
        ComplexPlane linear =
            SharedPropagator().Propagate(wrp, wavelength, -setup.z, pitch, Padding::Linear, setup.slmWidth,
                                         setup.slmHeight);
        PropagateWrpToSlm(wrp, c, options);
        EXPECT_LT(RelativeL2(SlmWindow(wrp, layout), linear), 1e-6) << c;
    }
}

// The table of docs/propagation.md "Accuracy" (slow; run with --gtest_also_run_disabled_tests
// --gtest_filter='AsmAccuracy.DISABLED_Table').
TEST(AsmAccuracy, DISABLED_Table) {
    SlmSpec slm;
    for (AccuracySetup setup : {AccuracySetup{256, 192, 4e-3}, AccuracySetup{320, 180, 10e-3},
                                AccuracySetup{256, 192, 10e-3}}) {
        for (int c = 0; c < kChannels; ++c) {
            PaddingErrors e = MeasurePadding(setup, slm.wavelengths[c], 8, true);
            std::printf("| %d x %d, z_w %.0f mm | %.0f nm | %.1e | %.1e | %.2e | %.2e | %.2e | %.2e |\n",
                        setup.slmWidth, setup.slmHeight, setup.z * 1e3, slm.wavelengths[c] * 1e9, e.four, e.six,
                        e.guard, e.doubled, e.linearGridSampled, e.linear);
            std::fflush(stdout);
        }
    }
}

// The full 1920 x 1080 SLM (z_w = 10 mm), where an 8x reference does not fit: each choice
// against "linear", itself within 5e-4 of converged above (slow; run as DISABLED_Table).
TEST(AsmAccuracy, DISABLED_FullSize) {
    const AccuracySetup setup{1920, 1080, 10e-3};
    const double pitch = 4.5e-6;
    SlmSpec slm;
    for (int c = 0; c < kChannels; ++c) {
        double wavelength = slm.wavelengths[c];
        ComplexPlane wrp = PointDiskWrp(setup, wavelength, pitch, 7);
        ComplexPlane linear =
            SharedPropagator().Propagate(wrp, wavelength, -setup.z, pitch, Padding::Linear, 1920, 1080);
        double guard = RelativeL2(PaddedWindow(wrp, 1920, 1080, wavelength, setup.z, pitch, wrp.width, wrp.height),
                                  linear);
        double doubled = RelativeL2(PaddedWindow(wrp, 1920, 1080, wavelength, setup.z, pitch, 3840, 2160), linear);
        std::printf("| 1920 x 1080, z_w 10 mm (against linear) | %.0f nm | guard %.2e | 2x %.2e |\n",
                    wavelength * 1e9, guard, doubled);
        std::fflush(stdout);
    }
}

// Caching: a second propagation with the same key plans nothing and builds no transfer
// function; a new distance builds one more transfer function, no plan. The default planner
// (Estimate) writes no wisdom. With FftPlanner::Measure, Measure() writes the wisdom file, and
// after FFTW forgets its wisdom a new propagator (as a new process would) plans from the file
// without measuring. Planning works on scratch memory: the first propagation of a new size
// gives the right answer.
TEST(AsmCache, ReusesPlansAndTransferFunctionsAndWritesWisdom) {
    namespace fs = std::filesystem;
    fs::path dir = fs::temp_directory_path() / ("holo-asm-cache-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    {
        auto lock = FftwLock();
        fftwf_forget_wisdom();  // as in a fresh process without a cache
    }
    const double pitch = 4.5e-6;
    ComplexPlane original = Gaussian(50, 42, pitch, 3 * pitch);
    {
        AsmPropagator asmp(AsmSettings{dir.string(), 2});
        ComplexPlane first = original;
        asmp.PropagateInPlace(first, kGreen, 0.0, pitch);  // z = 0: the identity
        EXPECT_LT(RelativeL2(first, original), 1e-6);
        AsmStats s = asmp.Stats();
        EXPECT_EQ(s.fft.plansEstimated, 1);
        EXPECT_EQ(s.fft.plansMeasured, 0);
        EXPECT_EQ(s.fft.plansFromWisdom, 0);
        EXPECT_EQ(s.transfersBuilt, 1);
        EXPECT_EQ(s.fft.wisdomSaves, 0);

        ComplexPlane second = original;
        asmp.PropagateInPlace(second, kGreen, 0.0, pitch);
        s = asmp.Stats();
        EXPECT_EQ(s.fft.PlansCreated(), 1);
        EXPECT_EQ(s.transfersBuilt, 1);
        EXPECT_EQ(s.transfersReused, 1);

        asmp.PropagateInPlace(second, kGreen, 1e-3, pitch);
        s = asmp.Stats();
        EXPECT_EQ(s.fft.PlansCreated(), 1);
        EXPECT_EQ(s.transfersBuilt, 2);
        EXPECT_EQ(s.propagations, 3);
        EXPECT_EQ(asmp.WisdomPath(), (dir / "fftw3f.wisdom").string());
    }
    EXPECT_FALSE(fs::exists(dir / "fftw3f.wisdom"));
    {
        FftPlanCache plans(dir.string(), 2, FftPlanner::Measure);
        plans.Measure(50, 42);
        EXPECT_EQ(plans.Stats().plansMeasured, 1);
        EXPECT_EQ(plans.Stats().wisdomSaves, 1);
    }
    ASSERT_TRUE(fs::exists(dir / "fftw3f.wisdom"));
    EXPECT_GT(fs::file_size(dir / "fftw3f.wisdom"), 0u);
    {
        auto lock = FftwLock();
        fftwf_forget_wisdom();
    }
    {
        AsmSettings settings{dir.string(), 2};
        settings.planner = FftPlanner::Measure;
        AsmPropagator asmp(settings);
        ComplexPlane field = original;
        asmp.PropagateInPlace(field, kGreen, 0.0, pitch);
        EXPECT_LT(RelativeL2(field, original), 1e-6);
        AsmStats s = asmp.Stats();
        EXPECT_EQ(s.fft.plansMeasured, 0);
        EXPECT_EQ(s.fft.plansFromWisdom, 1);
        EXPECT_EQ(s.fft.wisdomSaves, 0);
        // A size the wisdom lacks: FFTW_ESTIMATE, no measuring in the middle of a run.
        ComplexPlane other(36, 30);
        asmp.PropagateInPlace(other, kGreen, 0.0, pitch);
        s = asmp.Stats();
        EXPECT_EQ(s.fft.plansEstimated, 1);
        EXPECT_EQ(s.fft.plansMeasured, 0);
    }
    fs::remove_all(dir);
}

// The output bytes of a run depend neither on what the cache held nor on the thread count
// (DESIGN.md "Time multiplexing"). A linear-padding propagation (Refined transfer function:
// FFTs in its construction too) with two empty cache folders and 1 and 3 threads; then the
// first folder warm (the transfer function read from disk); then with measured wisdom for the
// grid in the same process (FFTW_ESTIMATE would use it if it were in memory). All bit for bit.
TEST(AsmDeterminism, OutputBytesIndependentOfCacheAndThreads) {
    namespace fs = std::filesystem;
    const fs::path root = fs::temp_directory_path() / ("holo-asm-determinism-" + std::to_string(::getpid()));
    fs::remove_all(root);
    const double pitch = 4.5e-6, z = -2e-3;
    const ComplexPlane input = Gaussian(112, 90, pitch, 4 * pitch, 3 * pitch, -2 * pitch);
    auto run = [&](const fs::path& dir, int threads, FftPlanner planner, AsmStats* stats) {
        AsmSettings settings{dir.string(), threads};
        settings.planner = planner;
        AsmPropagator asmp(settings);
        ComplexPlane out = asmp.Propagate(input, kGreen, z, pitch, Padding::Linear, 80, 64);
        if (stats) *stats = asmp.Stats();
        return out;
    };
    auto same = [](const ComplexPlane& a, const ComplexPlane& b) {
        return a.size() == b.size() && std::memcmp(a.data.data(), b.data.data(), a.size() * sizeof(Complex)) == 0;
    };
    AsmStats s;
    const ComplexPlane one = run(root / "a", 1, FftPlanner::Estimate, &s);
    EXPECT_EQ(s.transfersBuilt, 1);
    EXPECT_EQ(s.transfersSaved, 1);
    EXPECT_EQ(s.fft.plansEstimated, 1);
    EXPECT_FALSE(fs::exists(root / "a" / "fftw3f.wisdom"));
    const ComplexPlane three = run(root / "b", 3, FftPlanner::Estimate, nullptr);
    EXPECT_TRUE(same(one, three));
    const ComplexPlane warm = run(root / "a", 1, FftPlanner::Estimate, &s);
    EXPECT_EQ(s.transfersLoaded, 1);
    EXPECT_EQ(s.transfersBuilt, 0);
    EXPECT_TRUE(same(one, warm));

    // Measured wisdom for this grid, in memory and on disk in folder c.
    PaddedLayout layout = ChoosePaddedLayout(112, 90, 80, 64, kGreen, std::abs(z), pitch, Padding::Linear);
    FftPlanCache measured((root / "c").string(), 2, FftPlanner::Measure);
    measured.Measure(layout.gridWidth, layout.gridHeight);
    const ComplexPlane measuredRun = run(root / "c", 2, FftPlanner::Measure, &s);
    EXPECT_EQ(s.fft.plansFromWisdom, 1);
    const ComplexPlane afterMeasured = run(root / "c", 2, FftPlanner::Estimate, &s);
    EXPECT_EQ(s.fft.plansEstimated, 1);
    EXPECT_TRUE(same(one, afterMeasured));
    // Measured plans are allowed to differ (in the last bits): print which they did.
    std::printf("measured plans on %d x %d: output %s the estimated plans' (rel. L2 %.2e)\n", layout.gridWidth,
                layout.gridHeight, same(one, measuredRun) ? "equals" : "differs from",
                RelativeL2(measuredRun, one));
    EXPECT_LT(RelativeL2(measuredRun, one), 1e-5);
    fs::remove_all(root);
}

// The vectorised row fill (transfer_fill.h) against TransferValue in double, value by value,
// on the reference grid's rows (4200 x 2500 at 4.5 um, z = -10 mm, Refined's finer band limit),
// a band-limited one (256 x 192, z = 0.2 m: the limit inside the grid) and through a pupil.
// The error is float rounding only: measured max |fast - double| 6.0e-8 of |H| = 1 (half an ulp
// of float near 1 is 6e-8); tolerance 1.5e-7.
TEST(AsmTransferFill, MatchesDoublePrecisionTransferValue) {
    struct Case {
        int nx, ny;
        double pitch, z, wavelength;
        bool limited;
        std::optional<Pupil> pupil;
    };
    const std::vector<Case> cases = {
        {4200, 2500, 4.5e-6, -0.01, 638e-9, true, std::nullopt},
        {4200, 2500, 4.5e-6, -0.01, 450e-9, true, std::nullopt},
        {256, 192, 4.5e-6, 0.2, 520e-9, true, std::nullopt},
        {300, 200, 4e-6, 3e-3, 520e-9, false, Pupil{0.3, -0.2, 0.5}},
    };
    double worst = 0.0;
    int64_t zeroMismatches = 0;
    for (const Case& c : cases) {
        const double du = 1.0 / (c.nx * c.pitch), dv = 1.0 / (c.ny * c.pitch);
        const double inf = std::numeric_limits<double>::infinity();
        TransferRow row;
        row.wavelength = c.wavelength;
        row.z = c.z;
        row.pitch = c.pitch;
        row.uLimit = c.limited ? BandLimitFrequency(c.wavelength, c.z, du) : inf;
        row.vLimit = c.limited ? BandLimitFrequency(c.wavelength, c.z, dv) : inf;
        row.pupil = c.pupil ? &*c.pupil : nullptr;
        std::vector<double> fx(c.nx);
        for (int k = 0; k < c.nx; ++k) fx[k] = BinFrequency(k, c.nx, c.pitch);
        std::vector<Complex> values(c.nx);
        for (int ky = 0; ky < c.ny; ky += std::max(1, c.ny / 64)) {
            row.fy = -BinFrequency(ky, c.ny, c.pitch);
            FillTransferRow(row, fx.data(), c.nx, values.data());
            for (int kx = 0; kx < c.nx; ++kx) {
                cd expected = TransferValue(fx[kx], row.fy, c.wavelength, c.z, c.pitch, row.uLimit, row.vLimit,
                                            row.pupil);
                zeroMismatches += (expected == cd(0.0)) != (cd(values[kx]) == cd(0.0));
                worst = std::max(worst, std::abs(cd(values[kx]) - expected));
            }
        }
    }
    std::printf("fast transfer fill: max |fast - TransferValue| %.2e, zero/non-zero mismatches %lld\n", worst,
                (long long)zeroMismatches);
    EXPECT_EQ(zeroMismatches, 0);
    EXPECT_LT(worst, 1.5e-7);
}

// BuildTransferFunction computes rows 0 .. ny/2 and copies each lower row from its mirror
// (fy -> -fy) where the pupil is centred in y: every bin must be the bits a row-by-row fill
// gives (even and odd ny, band limit on and off, no pupil, a pupil off-centre in x only, and
// one off-centre in y, which is filled row by row). Measured: 0 bins differ.
TEST(AsmTransfer, MirroredRowsAreTheRowByRowValues) {
    struct Case {
        int nx, ny;
        double z, wavelength;
        BandLimit band;
        std::optional<Pupil> pupil;
    };
    const double pitch = 4.5e-6;
    const std::vector<Case> cases = {
        {300, 200, -0.01, 638e-9, BandLimit::Matsushima, std::nullopt},
        {301, 201, 0.004, 450e-9, BandLimit::Matsushima, std::nullopt},
        {256, 191, 0.2, 520e-9, BandLimit::Off, std::nullopt},
        {200, 150, 3e-3, 520e-9, BandLimit::Off, Pupil{0.3, 0.0, 0.5}},
        {200, 151, 3e-3, 520e-9, BandLimit::Matsushima, Pupil{0.1, -0.2, 0.6}},
    };
    int64_t differing = 0, bins = 0;
    for (const Case& c : cases) {
        TransferSpec spec;
        spec.wavelength = c.wavelength;
        spec.z = c.z;
        spec.pitch = pitch;
        spec.nx = c.nx;
        spec.ny = c.ny;
        spec.pupil = c.pupil;
        spec.bandLimit = c.band;
        std::vector<Complex> built(std::size_t(c.nx) * c.ny);
        BuildTransferFunction(spec, built.data());
        const double du = 1.0 / (c.nx * pitch), dv = 1.0 / (c.ny * pitch);
        const bool limited = c.band == BandLimit::Matsushima;
        const double inf = std::numeric_limits<double>::infinity();
        TransferRow row;
        row.wavelength = c.wavelength;
        row.z = c.z;
        row.pitch = pitch;
        row.uLimit = limited ? BandLimitFrequency(c.wavelength, c.z, du) : inf;
        row.vLimit = limited ? BandLimitFrequency(c.wavelength, c.z, dv) : inf;
        row.pupil = c.pupil ? &*c.pupil : nullptr;
        row.norm = 1.0 / (double(c.nx) * double(c.ny));
        auto signedBin = [](int k, int n) { return 2 * k < n ? k : k - n; };
        std::vector<double> fx(c.nx);
        for (int k = 0; k < c.nx; ++k) fx[k] = double(signedBin(k, c.nx)) * du;
        std::vector<Complex> expected(c.nx);
        for (int ky = 0; ky < c.ny; ++ky) {
            row.fy = -double(signedBin(ky, c.ny)) * dv;
            FillTransferRow(row, fx.data(), c.nx, expected.data());
            for (int kx = 0; kx < c.nx; ++kx, ++bins)
                differing += std::memcmp(&expected[kx], &built[std::size_t(ky) * c.nx + kx], sizeof(Complex)) != 0;
        }
    }
    std::printf("mirrored transfer rows: %lld of %lld bins differ from the row-by-row fill\n", (long long)differing,
                (long long)bins);
    EXPECT_EQ(differing, 0);
}

// The disk cache ignores what it cannot trust: a wrong key, a flipped value byte (checksum),
// a truncated or longer file; a propagator then builds anew, with the same bytes.
TEST(AsmTransferDisk, CorruptFilesAreIgnored) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("holo-asm-transfer-disk-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    std::vector<Complex> values(1000);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = Complex(float(i), -0.5f * float(i));
    const std::string key = "test key\nline 2";
    const std::string path = TransferCachePath(dir.string(), key);
    ASSERT_TRUE(SaveTransferFile(path, key, values.data(), values.size(), std::size_t(1) << 30));
    auto load = [&](const std::string& k, std::size_t count) { return MapTransferFile(path, k, count) != nullptr; };
    {
        auto mapped = MapTransferFile(path, key, values.size());
        ASSERT_NE(mapped, nullptr);
        EXPECT_EQ(std::memcmp(mapped->Values(), values.data(), values.size() * sizeof(Complex)), 0);
        EXPECT_EQ(reinterpret_cast<std::uintptr_t>(mapped->Values()) % 64, 0u);
    }
    EXPECT_FALSE(load("other key", values.size()));
    EXPECT_FALSE(load(key, values.size() - 1));
    const auto size = fs::file_size(path);
    auto rewrite = [&](auto change) {
        std::string bytes = holo::testing::ReadText(path);
        change(bytes);
        holo::testing::WriteText(path, bytes);
    };
    rewrite([&](std::string& b) { b[size / 2] ^= 0x10; });
    EXPECT_FALSE(load(key, values.size()));
    rewrite([&](std::string& b) { b[size / 2] ^= 0x10; });  // restored
    EXPECT_TRUE(load(key, values.size()));
    rewrite([&](std::string& b) { b.resize(size - 5); });
    EXPECT_FALSE(load(key, values.size()));
    rewrite([&](std::string& b) { b.resize(size + 3, 'x'); });
    EXPECT_FALSE(load(key, values.size()));

    // A propagator that finds garbage where its transfer file should be.
    const double pitch = 4.5e-6;
    const ComplexPlane input = Gaussian(40, 36, pitch, 3 * pitch);
    auto run = [&](AsmStats& stats) {
        AsmPropagator asmp(AsmSettings{dir.string(), 2});
        ComplexPlane out = asmp.Propagate(input, kGreen, -1e-3, pitch, Padding::Linear, 32, 24);
        stats = asmp.Stats();
        return out;
    };
    AsmStats s;
    const ComplexPlane first = run(s);
    ASSERT_EQ(s.transfersSaved, 1);
    for (const fs::directory_entry& e : fs::directory_iterator(dir / "transfer"))
        if (e.path().filename() != fs::path(path).filename()) {
            std::string bytes = holo::testing::ReadText(e.path().string());
            bytes[bytes.size() - 20] ^= 0x01;
            holo::testing::WriteText(e.path().string(), bytes);
        }
    const ComplexPlane again = run(s);
    EXPECT_EQ(s.transfersLoaded, 0);
    EXPECT_EQ(s.transfersBuilt, 1);
    EXPECT_EQ(std::memcmp(first.data.data(), again.data.data(), first.size() * sizeof(Complex)), 0);
    fs::remove_all(dir);
}

TEST(AsmCache, CacheDirectoryPrecedence) {
    EXPECT_EQ(ResolveCacheDirectory("/some/dir"), "/some/dir");
    const char* old = std::getenv("HOLO_CACHE_DIR");
    std::string saved = old ? old : "";
    ::setenv("HOLO_CACHE_DIR", "/from/env", 1);
    EXPECT_EQ(ResolveCacheDirectory(""), "/from/env");
    ::unsetenv("HOLO_CACHE_DIR");
    if (const char* home = std::getenv("HOME")) {
        EXPECT_EQ(ResolveCacheDirectory(""), std::string(home) + "/.cache/holo");
    }
    if (old) ::setenv("HOLO_CACHE_DIR", saved.c_str(), 1);
}

// Least recently used transfer functions go when the cache is over its budget.
TEST(AsmCache, EvictsLeastRecentlyUsedTransferFunctions) {
    AsmSettings settings;
    settings.threads = 1;
    settings.cacheDir = "";
    settings.transferCacheBytes = 2 * 32 * 32 * sizeof(Complex);  // two 32 x 32 functions
    AsmPropagator asmp(settings);
    ComplexPlane field(32, 32);
    for (double z : {1e-3, 2e-3, 1e-3, 3e-3, 1e-3}) asmp.PropagateInPlace(field, kGreen, z, 4.5e-6);
    AsmStats s = asmp.Stats();
    EXPECT_EQ(s.transfersBuilt, 3);  // 1 mm stays in use throughout
    EXPECT_EQ(s.transfersReused, 2);
    EXPECT_EQ(s.transfersEvicted, 1);
}

// Several threads propagating at once through one propagator (new sizes and distances, so
// plans and transfer functions are made concurrently) get what one thread gets, bit for bit.
TEST(AsmCache, ConcurrentPropagationsAgreeWithSerialOnes) {
    const double pitch = 4.5e-6;
    struct Job {
        int width, height;
        double z;
    };
    std::vector<Job> jobs = {{44, 36, 1e-3}, {60, 28, 2e-3}, {44, 36, 2e-3},
                             {60, 28, 1e-3}, {44, 36, 1e-3}, {60, 28, 2e-3}};
    auto input = [&](const Job& job) {
        return Gaussian(job.width, job.height, pitch, 3 * pitch, pitch, -pitch);
    };
    AsmPropagator concurrent(AsmSettings{"", 2});
    std::vector<ComplexPlane> results(jobs.size());
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < jobs.size(); ++t)
        threads.emplace_back([&, t] {
            results[t] = input(jobs[t]);
            concurrent.PropagateInPlace(results[t], kGreen, jobs[t].z, pitch);
        });
    for (std::thread& t : threads) t.join();
    AsmPropagator serial(AsmSettings{"", 2});
    for (std::size_t t = 0; t < jobs.size(); ++t) {
        ComplexPlane expected = input(jobs[t]);
        serial.PropagateInPlace(expected, kGreen, jobs[t].z, pitch);
        EXPECT_EQ(RelativeL2(results[t], expected), 0.0) << t;
    }
    AsmStats s = concurrent.Stats();
    EXPECT_EQ(s.fft.PlansCreated(), 2);
    EXPECT_EQ(s.transfersBuilt, 4);  // 6 jobs, 4 distinct keys: built once each
    EXPECT_EQ(s.transfersBuilt + s.transfersReused, 6);
}

}  // namespace
}  // namespace holo
