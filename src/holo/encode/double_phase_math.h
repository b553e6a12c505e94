// The per-pixel maths of double-phase coding (double_phase.h) in the common subset of C++20
// and GLSL 4.50, shared by the CPU's DoublePhase and the GPU's encoder
// (gpu/shaders/encode.comp), so that both code a pixel by the same operations: its squared
// amplitude, the scale's inverse from the largest of them, acos of the amplitude by a
// polynomial (no library call, so the same on every device and vectorised on the CPU), and
// the checkerboard's phase wrapped to [0, 2 pi). fragment_math.h explains the macros.
#ifndef HOLO_ENCODE_DOUBLE_PHASE_MATH_H
#define HOLO_ENCODE_DOUBLE_PHASE_MATH_H

#ifdef __cplusplus
#include <bit>
#include <cmath>
#include <cstdint>
#define HOLO_DP_FN inline
#define HOLO_DP_PRECISE
#define HOLO_DP_SQRT(x) std::sqrt(x)
// c ? a : b without a branch: GCC does not if-convert float selects under its default
// -ftrapping-math, and a branch on a random phase's sign is mispredicted half the time.
#define HOLO_DP_SELECT(c, a, b) ::holo::detail::DoublePhaseSelect(c, a, b)
namespace holo {
namespace detail {
inline float DoublePhaseSelect(bool c, float a, float b) {
    const uint32_t mask = 0u - uint32_t(c);
    return std::bit_cast<float>((std::bit_cast<uint32_t>(a) & mask) | (std::bit_cast<uint32_t>(b) & ~mask));
}
}  // namespace detail
#else
#define HOLO_DP_FN
#define HOLO_DP_PRECISE precise
#define HOLO_DP_SQRT(x) sqrt(x)
#define HOLO_DP_SELECT(c, a, b) ((c) ? (a) : (b))
#endif

// 2 pi rounded to float (float(kTwoPi)).
#define HOLO_DP_TWO_PI 6.28318530717958647692f

// |u|^2 of the pixel u = re + j im, unfused (a device must not contract it into an FMA, so
// that the peak and every amplitude are the host's).
HOLO_DP_FN float DoublePhaseNorm(float re, float im) {
    HOLO_DP_PRECISE float re2 = re * re;
    HOLO_DP_PRECISE float norm = re2 + im * im;
    return norm;
}

// The inverse of the amplitude scale when the scale is the field's largest amplitude: the
// largest DoublePhaseNorm is `peakNorm`; a dark field (0) codes every pixel as amplitude 0.
HOLO_DP_FN float DoublePhaseInverseScale(float peakNorm) {
    const float scale = HOLO_DP_SQRT(peakNorm);
    return scale > 0.0f ? 1.0f / scale : 0.0f;
}

// acos(x) for x in [0, 1]: sqrt(1 - x) times a degree-7 polynomial (Abramowitz and Stegun
// 4.4.46, absolute error 2e-8), in float. Tested against the double acos: 2.3e-7 rad at most.
HOLO_DP_FN float DoublePhaseAcos(float x) {
    float p = -0.0012624911f;
    p = p * x + 0.0066700901f;
    p = p * x - 0.0170881256f;
    p = p * x + 0.0308918810f;
    p = p * x - 0.0501743046f;
    p = p * x + 0.0889789874f;
    p = p * x - 0.2145988016f;
    p = p * x + 1.5707963050f;
    return HOLO_DP_SQRT(1.0f - x) * p;
}

// The phase of pixel (i, j) in radians, [0, 2 pi): its argument `arg` (FastArg) plus acos A
// where i + j is even (`odd` false), minus it where odd, A = min(1, |u| inverseScale). NaN
// (an amplitude or an argument) codes as amplitude 1 or phase 0, never undefined behaviour.
HOLO_DP_FN float DoublePhaseAt(float arg, float norm, float inverseScale, bool odd) {
    const float amplitude = HOLO_DP_SQRT(norm) * inverseScale;
    const float offset = DoublePhaseAcos(HOLO_DP_SELECT(amplitude < 1.0f, amplitude, 1.0f));
    // theta lies in [-3 pi / 2, 3 pi / 2]: one turn added to negative values wraps it.
    float theta = arg + HOLO_DP_SELECT(odd, -offset, offset);
    theta = HOLO_DP_SELECT(theta < 0.0f, theta + HOLO_DP_TWO_PI, theta);
    return HOLO_DP_SELECT(theta < HOLO_DP_TWO_PI, theta, 0.0f);  // float rounding up to 2 pi, NaN
}

#ifdef __cplusplus
}  // namespace holo
#endif

#endif  // HOLO_ENCODE_DOUBLE_PHASE_MATH_H
