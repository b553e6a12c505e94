// Counter-based random numbers (DESIGN.md "Time multiplexing"): every random choice is a
// pure function of (seed, frame, index, purpose), so a result does not depend on the
// thread count or on the order in which points are processed. The mixer is the SplitMix64
// finaliser (Steele, Lea and Flood 2014), applied over the four words in turn; its code is in
// random_math.h, which the GPU's shaders include too.
#pragma once

#include <cstdint>

#include "holo/util/random_math.h"

namespace holo {

// What a random number is for: two stages drawing for the same point never share a stream.
enum class RandomPurpose : uint32_t {
    ImagePosition = HOLO_PURPOSE_IMAGE_POSITION,    // raycast: image sample (x, y)
    ImageRejection = HOLO_PURPOSE_IMAGE_REJECTION,  // foveated sampling: attempts after the first
    Lens = HOLO_PURPOSE_LENS,                       // raycast: point on the circle of confusion
    GbufferPixel = HOLO_PURPOSE_GBUFFER_PIXEL,      // gbuffer: which pixel a sample takes
    ViewportSample = HOLO_PURPOSE_VIEWPORT_SAMPLE,  // viewports: the CDF draw
    SurfaceTriangle,                                // surface: triangle by area
    SurfaceBarycentric,                             // surface: position inside the triangle
    Channel = HOLO_PURPOSE_CHANNEL,                 // Eq. 3: xi_i
    Phase = HOLO_PURPOSE_PHASE,                     // phi_i of a diffuse point
    Occlusion,                                      // occlusion rays of the splatting stage (per segment)
};

// 64 random bits for (seed, frame, index, purpose).
constexpr uint64_t HashRandom(uint64_t seed, uint64_t frame, uint64_t index, RandomPurpose purpose) {
    return RandomIndexBits(RandomFrameKey(seed, frame), index, uint64_t(purpose));
}

// Uniform in [0, 1) from the top 53 bits.
// random_math.h UnitDoubleOf, which the GPU's projection runs too.
constexpr double UnitDouble(uint64_t bits) { return UnitDoubleOf(bits); }
static_assert(UnitDoubleOf(~uint64_t(0)) == 1.0 - 0x1.0p-53 && UnitDoubleOf(uint64_t(1) << 11) == 0x1.0p-53);
static_assert(uint32_t(RandomPurpose::Occlusion) == 10, "the purposes' numbers are part of every stream");
// UnitFloatHigh, UnitFloatLow: random_math.h.

// The random stream of one run and frame: Uniform(index, purpose).
struct FrameRandom {
    uint64_t seed = 1;
    uint64_t frame = 0;
    uint64_t Bits(uint64_t index, RandomPurpose purpose) const {
        return HashRandom(seed, frame, index, purpose);
    }
    double Uniform(uint64_t index, RandomPurpose purpose) const { return UnitDouble(Bits(index, purpose)); }
};

}  // namespace holo
