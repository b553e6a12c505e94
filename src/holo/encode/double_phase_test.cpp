#include "holo/encode/double_phase.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <complex>

#include "holo/core/slm.h"
#include "holo/encode/double_phase_math.h"
#include "holo/encode/phase.h"

namespace holo {
namespace {

using ComplexD = std::complex<double>;
using Grid = std::vector<ComplexD>;

// A smooth, periodic test field on W x H: amplitude in [0.2, 0.8], a tilt of 3 cycles across
// and a sinusoidal phase of 1.5 rad: band-limited well inside a quarter of the sampling rate.
ComplexPlane SmoothField(int w, int h) {
    ComplexPlane field(w, h);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            double amplitude = 0.5 + 0.3 * std::cos(kTwoPi * 2 * i / w) * std::cos(kTwoPi * j / h);
            double phase = kTwoPi * 3 * i / w + 1.5 * std::sin(kTwoPi * j / h);
            field(i, j) = Complex(std::polar(amplitude, phase));
        }
    return field;
}

// Separable 2-D DFT in double (a reference, O(N^3) for the small test grids).
Grid Dft(const Grid& in, int w, int h, int sign) {
    Grid rows(in.size()), out(in.size());
    for (int j = 0; j < h; ++j)
        for (int k = 0; k < w; ++k) {
            ComplexD sum = 0;
            for (int i = 0; i < w; ++i) sum += in[j * w + i] * std::polar(1.0, sign * kTwoPi * k * i / w);
            rows[j * w + k] = sum;
        }
    for (int k = 0; k < w; ++k)
        for (int l = 0; l < h; ++l) {
            ComplexD sum = 0;
            for (int j = 0; j < h; ++j) sum += rows[j * w + k] * std::polar(1.0, sign * kTwoPi * l * j / h);
            out[l * w + k] = sum;
        }
    return out;
}

// Ideal low-pass: keeps spatial frequencies below a quarter of the sampling rate in each axis
// (the checkerboard term sits at half the rate).
Grid LowPass(const Grid& in, int w, int h) {
    Grid spectrum = Dft(in, w, h, -1);
    for (int l = 0; l < h; ++l)
        for (int k = 0; k < w; ++k) {
            int fk = k <= w / 2 ? k : k - w, fl = l <= h / 2 ? l : l - h;
            if (std::abs(fk) >= w / 4 || std::abs(fl) >= h / 4) spectrum[l * w + k] = 0;
        }
    Grid out = Dft(spectrum, w, h, +1);
    for (ComplexD& v : out) v /= double(w) * h;
    return out;
}

Grid Unit(const RealPlane& phase) {
    Grid g(phase.size());
    for (std::size_t k = 0; k < phase.size(); ++k) g[k] = std::polar(1.0, double(phase.data[k]));
    return g;
}

Grid ToGrid(const ComplexPlane& field) { return Grid(field.data.begin(), field.data.end()); }

double RelativeRmsError(const Grid& a, const Grid& reference) {
    double error = 0, norm = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
        error += std::norm(a[k] - reference[k]), norm += std::norm(reference[k]);
    return std::sqrt(error / norm);
}

// The shared acos (double_phase_math.h, the CPU's and the GPU's) against the double acos at
// every 64th float of [0, 1] and at the ends. Tolerance 3e-7 rad (a LUT bin is 9.6e-5);
// measured 2.3e-7 (two float ulps of the result), largest near x = 0.125.
TEST(EncodeDoublePhase, PolynomialAcos) {
    double worst = 0.0, at = 0.0;
    const uint32_t one = std::bit_cast<uint32_t>(1.0f);
    for (uint32_t bits = 0; bits <= one; bits += (bits + 64 > one && bits != one) ? one - bits : 64) {
        const float x = std::bit_cast<float>(bits);
        const double error = std::abs(double(DoublePhaseAcos(x)) - std::acos(double(x)));
        if (error > worst) worst = error, at = x;
    }
    std::printf("[ double-phase ] polynomial acos: largest error %.3g rad at x = %.6f\n", worst, at);
    EXPECT_LT(worst, 3e-7);
    EXPECT_EQ(DoublePhaseAcos(1.0f), 0.0f);
}

TEST(EncodeDoublePhase, CheckerboardOfTheTwoPhases) {
    ComplexPlane field = SmoothField(16, 8);
    RealPlane phase = DoublePhase(field, {.amplitudeScale = 1.0f});
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 16; ++i) {
            double amplitude = std::abs(field(i, j)), phi = std::arg(field(i, j));
            double expected = phi + (((i + j) % 2) ? -1 : 1) * std::acos(amplitude);
            double d = std::remainder(double(phase(i, j)) - expected, kTwoPi);
            EXPECT_NEAR(d, 0.0, 2e-6) << i << " " << j;
            EXPECT_GE(phase(i, j), 0.0f);
            EXPECT_LT(phase(i, j), float(kTwoPi));
        }
    // The pair identity A e^{j phi} = (e^{j(phi + acos A)} + e^{j(phi - acos A)}) / 2 for
    // horizontal neighbours of a constant field.
    ComplexPlane flat(2, 1);
    flat.data[0] = flat.data[1] = std::polar(0.3f, 1.0f);
    RealPlane pair = DoublePhase(flat, {.amplitudeScale = 1.0f});
    Complex mean = 0.5f * (std::polar(1.0f, pair.data[0]) + std::polar(1.0f, pair.data[1]));
    EXPECT_NEAR(std::abs(mean - flat.data[0]), 0.0f, 1e-6f);
}

// EncodeDoublePhase codes and looks up in one pass, a batch of a row at a time: the same
// levels as the phase plane through EncodeWrappedPhase, on rows longer than a batch (1037
// pixels: two batches and a remainder, odd, so the checkerboard's parity crosses them), with the
// peak's scale and a fixed one, NaN pixels among them.
TEST(EncodeDoublePhase, OnePassEqualsThePhasePlaneThroughTheLut) {
    ComplexPlane field(1037, 5);
    uint32_t state = 12345u;
    auto next = [&] { return float((state = state * 1664525u + 1013904223u) >> 8) / float(1u << 24); };
    for (Complex& v : field.data) v = std::polar(2.0f * next(), float(kTwoPi) * next());
    field.data[700] = Complex(std::nanf(""), 0.0f);
    const Lut lut = Lut::Linear();
    for (float scale : {0.0f, 1.5f}) {
        const std::vector<uint8_t> levels = EncodeDoublePhase(field, lut, {.amplitudeScale = scale});
        EXPECT_EQ(levels, EncodeWrappedPhase(DoublePhase(field, {.amplitudeScale = scale}), lut)) << scale;
    }
}

TEST(EncodeDoublePhase, NormalisesByMaxAmplitude) {
    ComplexPlane field(2, 1);
    field.data[0] = Complex(4.0f, 0.0f), field.data[1] = Complex(0.0f, 2.0f);
    RealPlane byMax = DoublePhase(field);                                // A = 1 and 0.5
    EXPECT_NEAR(byMax.data[0], 0.0f, 1e-6f);                             // acos(1) = 0
    EXPECT_NEAR(byMax.data[1], float(kPi / 2 - std::acos(0.5)), 1e-6f);  // odd pixel: phi - acos A
    RealPlane clipped = DoublePhase(field, {.amplitudeScale = 1.0f});    // both clip to A = 1
    EXPECT_NEAR(clipped.data[1], float(kPi / 2), 1e-6f);
    ComplexPlane zero(3, 3);
    for (float v : DoublePhase(zero).data) EXPECT_TRUE(std::isfinite(v));
}

// Low-pass filtered, the phase-only field equals the complex field. Measured on 64 x 64:
// ideal Fourier-plane low-pass, unquantised phases: relative RMS error 1.3e-7 (float
// rounding); through the 8-bit linear LUT: 6.8e-3 (quantisation noise, phase step 2 pi / 256);
// 2 x 2 box filter against the box-filtered field: 1.27e-2 (the box leaves a second-order
// residue, a quarter of the mixed derivative of the checkerboard term, which the field's
// phase tilt of 0.29 rad per pixel makes visible).
TEST(EncodeDoublePhase, LowPassRecoversComplexField) {
    const int w = 64, h = 64;
    ComplexPlane field = SmoothField(w, h);
    RealPlane phase = DoublePhase(field, {.amplitudeScale = 1.0f});
    const Grid reference = ToGrid(field);

    double fourier = RelativeRmsError(LowPass(Unit(phase), w, h), reference);
    EXPECT_LT(fourier, 1e-5);
    std::printf("[ double-phase ] ideal low-pass, unquantised: relative RMS error %.3g\n", fourier);

    Lut lut = Lut::Linear();
    std::vector<uint8_t> levels = EncodeDoublePhase(field, lut, {.amplitudeScale = 1.0f});
    Grid quantised = Unit(DecodePhase(levels, w, h, lut));
    double fourier8 = RelativeRmsError(LowPass(quantised, w, h), reference);
    EXPECT_LT(fourier8, 1e-2);
    std::printf("[ double-phase ] ideal low-pass, 8-bit linear LUT: relative RMS error %.3g\n", fourier8);

    // 2 x 2 box (two pixels of each phase) on the periodic grid, against the same box of U.
    auto box = [&](const Grid& g) {
        Grid out(g.size());
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i)
                out[j * w + i] = 0.25 * (g[j * w + i] + g[j * w + (i + 1) % w] + g[((j + 1) % h) * w + i] +
                                         g[((j + 1) % h) * w + (i + 1) % w]);
        return out;
    };
    double boxError = RelativeRmsError(box(Unit(phase)), box(reference));
    EXPECT_LT(boxError, 2e-2);
    std::printf("[ double-phase ] 2x2 box: relative RMS error %.3g\n", boxError);

    // Without the low-pass the phase-only field is far from the complex one.
    EXPECT_GT(RelativeRmsError(Unit(phase), reference), 0.5);
}

}  // namespace
}  // namespace holo
