// The per-fragment maths of splatting that both backends run: the sine/cosine polynomials of
// paper 3.4 (in turns) and the slopes of the 16 segment boundaries. Written in the common
// subset of C++20 and GLSL 4.50, so that psf.h (CPU) and the Vulkan compute shaders
// (gpu/shaders/splat.comp) include this one file and cannot drift apart.
//
// GLSL has no namespaces, references or `constexpr`: the macros below give each language
// its spelling. Only what both languages accept goes here (no templates, no std::).
#ifndef HOLO_SPLAT_FRAGMENT_MATH_H
#define HOLO_SPLAT_FRAGMENT_MATH_H

#ifdef __cplusplus
#include <cmath>
#define HOLO_SHARED_FN HOLO_HOST_DEVICE inline
#define HOLO_OUT(type) type&
#define HOLO_FMA(a, b, c) std::fma(a, b, c)
#define HOLO_ABS(x) std::fabs(x)
#define HOLO_CONST_ARRAY(type, name, size) inline constexpr type name[size] = {
#define HOLO_END_ARRAY }
#ifndef HOLO_HOST_DEVICE
#if defined(__CUDACC__) || defined(__HIPCC__)
#define HOLO_HOST_DEVICE __host__ __device__
#else
#define HOLO_HOST_DEVICE
#endif
#endif
namespace holo {
#else
#define HOLO_SHARED_FN
#define HOLO_OUT(type) out type
#define HOLO_FMA(a, b, c) fma(a, b, c)
#define HOLO_ABS(x) abs(x)
#define HOLO_CONST_ARRAY(type, name, size) const type name[size] = type[size](
#define HOLO_END_ARRAY )
#endif

// Accurate: minimax polynomials (Remez, fitted for holo in long double, rounded to float)
//   sin(2 pi t) = t P(t^2), degree 9, max error 5.9e-6 (6.2e-6 evaluated in float);
//   cos(2 pi t) = Q(t^2),   degree 10, max error 7.8e-7 (1.3e-6 evaluated in float).
// So the phase error is below 1e-5 rad, a hundred times inside DESIGN.md's 1e-3 rad.
HOLO_CONST_ARRAY(float, kSinTurnsPoly, 5)
    6.283055782e+00f, -4.133121490e+01f, 8.136681366e+01f, -7.447800446e+01f, 3.278140259e+01f
HOLO_END_ARRAY;
HOLO_CONST_ARRAY(float, kCosTurnsPoly, 6)
    9.999992251e-01f, -1.973898315e+01f, 6.492872620e+01f, -8.527239990e+01f, 5.879404068e+01f,
    -2.107678223e+01f
HOLO_END_ARRAY;

// cot(s pi / 8) for s = 1, 2, 3 (s = 4 is 0, s = 5..7 their negatives): the segment
// boundaries as slopes (paper 3.4: 16 angular segments). C++ only: GLSL needs an LF suffix
// on a double literal that C++ cannot parse, so the Vulkan backend passes these very values
// to the splat shader in its push constants.
#ifdef __cplusplus
inline constexpr double kCotEighthPi = 2.4142135623730950488;
inline constexpr double kCotQuarterPi = 1.0;
inline constexpr double kCotThreeEighthsPi = 0.41421356237309504880;
#endif

// Sine and cosine of 2 pi t for t in [-1/2, 1/2] (turns, already reduced), accurate form.
HOLO_SHARED_FN void SinCosTurnsAccurate(float t, HOLO_OUT(float) sine, HOLO_OUT(float) cosine) {
    const float t2 = t * t;
    float s = kSinTurnsPoly[4];
    for (int n = 3; n >= 0; --n) s = HOLO_FMA(s, t2, kSinTurnsPoly[n]);
    float c = kCosTurnsPoly[5];
    for (int n = 4; n >= 0; --n) c = HOLO_FMA(c, t2, kCosTurnsPoly[n]);
    sine = s * t;
    cosine = c;
}

// Fast: the paper's parabolic sine (section 3.4), sin x ~ 4 v (1 - |v|) with
// v = ((x / pi + 1) mod 2) - 1, and its cosine counterpart with x / pi - 1/2. With x = 2 pi t
// and t already in [-1/2, 1/2), v = 2 t; the cosine's shifted parabola is, on the same v,
// cos ~ -4 h (1 - |h|), h = |v| - 1/2 (the same piecewise parabola: 1 - 4 v^2 for |v| <= 1/2,
// 4 (1 - |v|)^2 - 1 beyond).
HOLO_SHARED_FN void SinCosTurnsFast(float t, HOLO_OUT(float) sine, HOLO_OUT(float) cosine) {
    const float v = 2.0f * t;
    const float h = HOLO_ABS(v) - 0.5f;
    sine = 4.0f * v * (1.0f - HOLO_ABS(v));
    cosine = -4.0f * h * (1.0f - HOLO_ABS(h));
}

#ifdef __cplusplus
}  // namespace holo
#endif

#endif  // HOLO_SPLAT_FRAGMENT_MATH_H
