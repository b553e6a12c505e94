// The counter-based hash of util/random.h in the common subset of C++20 and GLSL 4.50 (with
// GL_EXT_shader_explicit_arithmetic_types_int64), so that the host and the GPU's ray shaders
// (gpu/shaders/occlusion.rgen) draw the same numbers for the same (seed, frame, index,
// purpose). random.h gives the C++ side its names; the shaders include this file alone.
#ifndef HOLO_UTIL_RANDOM_MATH_H
#define HOLO_UTIL_RANDOM_MATH_H

#ifdef __cplusplus
#include <cstdint>
#define HOLO_RANDOM_FN constexpr inline
namespace holo {
#else
#define HOLO_RANDOM_FN
#endif
// A 64-bit constant from its two 32-bit halves (GLSL takes no 64-bit literal that C++ reads
// too: a suffix cannot be pasted on).
#define HOLO_U64(high, low) ((uint64_t(high) << 32) | uint64_t(low))

// The SplitMix64 finaliser (Steele, Lea and Flood 2014).
HOLO_RANDOM_FN uint64_t MixBits(uint64_t x) {
    x ^= x >> 30;
    x *= HOLO_U64(0xbf58476du, 0x1ce4e5b9u);
    x ^= x >> 27;
    x *= HOLO_U64(0x94d049bbu, 0x133111ebu);
    x ^= x >> 31;
    return x;
}

#define HOLO_RANDOM_GOLDEN HOLO_U64(0x9e3779b9u, 0x7f4a7c15u)

// The purposes (random.h RandomPurpose) whose streams the shaders draw themselves: the
// raycast scatterer's image position, foveated rejection attempts and lens point.
#define HOLO_PURPOSE_IMAGE_POSITION 1u
#define HOLO_PURPOSE_IMAGE_REJECTION 2u
#define HOLO_PURPOSE_LENS 3u
// and the gbuffer's choice of pixels (surface.comp picks them on the device).
#define HOLO_PURPOSE_GBUFFER_PIXEL 4u
// and viewports:K's draw of its points from its views (viewdraw.comp draws them on the device).
#define HOLO_PURPOSE_VIEWPORT_SAMPLE 5u
// and the projection's (project/assign_math.h): Eq. 3's xi_i and a diffuse point's phase.
#define HOLO_PURPOSE_CHANNEL 8u
#define HOLO_PURPOSE_PHASE 9u

// The part of the hash that depends on (seed, frame) only: one value per frame, which the
// host computes once and hands to a shader.
HOLO_RANDOM_FN uint64_t RandomFrameKey(uint64_t seed, uint64_t frame) {
    const uint64_t h = MixBits(seed + HOLO_RANDOM_GOLDEN);
    return MixBits(h ^ (frame + 2 * HOLO_RANDOM_GOLDEN));
}

// 64 random bits for (frame key, index, purpose): HashRandom(seed, frame, index, purpose)
// is RandomIndexBits(RandomFrameKey(seed, frame), index, purpose).
HOLO_RANDOM_FN uint64_t RandomIndexBits(uint64_t frameKey, uint64_t index, uint64_t purpose) {
    const uint64_t h = MixBits(frameKey ^ (index + 3 * HOLO_RANDOM_GOLDEN));
    return MixBits(h ^ (purpose * HOLO_RANDOM_GOLDEN));
}

// Uniform in [0, 1) from the top 53 bits (2^-53 exactly: the float literal is a power of two).
HOLO_RANDOM_FN double UnitDoubleOf(uint64_t bits) {
    return double(bits >> 11) * double(1.1102230246251565e-16f);
}

// A uniform index in [0, n) from 64 random bits (n >= 1): floor(UnitDoubleOf(bits) n), kept
// below n.
HOLO_RANDOM_FN uint64_t UniformIndexOf(uint64_t bits, uint64_t n) {
    const uint64_t i = uint64_t(UnitDoubleOf(bits) * double(n));
    return i < n - 1 ? i : n - 1;
}

// Two independent uniforms in [0, 1), 24 bits each, from one 64-bit hash (2^-24 exactly).
HOLO_RANDOM_FN float UnitFloatHigh(uint64_t bits) { return float(bits >> 40) * 5.9604644775390625e-8f; }
HOLO_RANDOM_FN float UnitFloatLow(uint64_t bits) {
    return float((bits >> 8) & HOLO_U64(0x0u, 0xffffffu)) * 5.9604644775390625e-8f;
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_RANDOM_FN

#endif  // HOLO_UTIL_RANDOM_MATH_H
