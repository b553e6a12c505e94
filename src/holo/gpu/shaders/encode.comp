#version 450
// Encoding of the SLM window of each channel's propagated WRP, by mode:
//   0: phase-only (encode/phase.h): arg by FastArg, its LUT bin by PhaseBin, the level from
//      the channel's 65536-entry table;
//   1: double-phase's peak: the largest squared amplitude of each channel's window, into
//      peak[channel] (as float bits: for non-negative floats integer order is float order;
//      the host clears it first);
//   2: double-phase coding (encode/double_phase.h): each pixel's phase by DoublePhaseAt
//      (encode/double_phase_math.h, the CPU's own function) with the scale from mode 1, its
//      bin by WrappedPhaseBin, the level from the table.
// Four levels per uint, so the read-back is the 8-bit maps themselves.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer Field { vec2 field[]; };  // 3 WRP planes
layout(std430, set = 0, binding = 1) readonly buffer Table { uint table[]; };  // 3 x 65536 levels, packed
layout(std430, set = 0, binding = 2) writeonly buffer Levels { uint levels[]; };  // 3 x words
layout(std430, set = 0, binding = 3) coherent buffer Peaks { uint peak[]; };  // 3: mode 1's maxima
layout(push_constant) uniform Push {
    int gridWidth;
    uint planeStride;  // grid pixels per channel
    int windowX, windowY, width, height;
    uint words;  // ceil(width * height / 4): uints per channel
    float binsPerRadian;  // encode/phase.h detail::kBinsPerRadian, from the host
    uint mode;
} pc;

#include "holo/encode/double_phase_math.h"

// encode/phase.h FastArg, operation for operation.
float FastArg(float re, float im) {
    const float kPiF = 3.14159265358979, kHalfPiF = 1.57079632679490;
    const uint kSign = 0x80000000u, kMinNormal = 0x00800000u;
    const uint reBits = floatBitsToUint(re), imBits = floatBitsToUint(im);
    const uint ax = reBits & ~kSign, ay = imBits & ~kSign;
    const bool steep = int(ay) > int(ax);
    const uint big = steep ? ay : ax, small = steep ? ax : ay;
    const uint divisor = int(big) < int(kMinNormal) ? kMinNormal : big;
    const float a = uintBitsToFloat(small) / uintBitsToFloat(divisor);
    const float s = a * a;
    float r = -0.0040545043;
    r = r * s + 0.021862727;
    r = r * s - 0.055911988;
    r = r * s + 0.096421722;
    r = r * s - 0.13908619;
    r = r * s + 0.19946564;
    r = r * s - 0.33329861;
    r = r * s + 0.99999934;
    r *= a;
    r = steep ? kHalfPiF - r : r;
    r = (reBits >> 31) != 0u ? kPiF - r : r;
    return uintBitsToFloat(floatBitsToUint(r) ^ (imBits & kSign));
}

// encode/phase.h PhaseBin: floor(arg N / 2 pi) mod N; NaN and the rounding up to N give 0.
uint PhaseBin(float arg) {
    const float kTableSize = 65536.0;
    float t = arg * pc.binsPerRadian;
    if (t < 0.0) t += kTableSize;
    return (t >= 0.0 && t < kTableSize) ? uint(t) : 0u;
}

// encode/phase.h WrappedPhaseBin: any real phase, wrapped to [0, 2 pi) first.
uint WrappedPhaseBin(float phase) {
    const float kTableSize = 65536.0;
    float t = phase * pc.binsPerRadian;
    t -= kTableSize * floor(t * (1.0 / kTableSize));
    return (t >= 0.0 && t < kTableSize) ? uint(t) : 0u;
}

vec2 WindowPixel(uint channel, uint n, out bool odd) {
    const int i = int(n % uint(pc.width)), j = int(n / uint(pc.width));
    odd = ((i + j) & 1) != 0;
    return field[channel * pc.planeStride + uint((j + pc.windowY) * pc.gridWidth + i + pc.windowX)];
}

shared float best[256];

// Mode 1: each invocation's largest squared amplitude (NaN passed over), the workgroup's by a
// tree in shared memory, one atomic per workgroup.
void FindPeak(uint channel, uint stride, uint pixels) {
    float m = 0.0;
    bool odd;
    for (uint n = gl_GlobalInvocationID.x; n < pixels; n += stride) {
        const vec2 v = WindowPixel(channel, n, odd);
        const float norm = DoublePhaseNorm(v.x, v.y);
        m = norm > m ? norm : m;
    }
    best[gl_LocalInvocationID.x] = m;
    barrier();
    for (uint half_ = 128u; half_ > 0u; half_ >>= 1) {
        if (gl_LocalInvocationID.x < half_) {
            const float other = best[gl_LocalInvocationID.x + half_];
            best[gl_LocalInvocationID.x] = max(best[gl_LocalInvocationID.x], other);
        }
        barrier();
    }
    if (gl_LocalInvocationID.x == 0u) atomicMax(peak[channel], floatBitsToUint(best[0]));
}

void main() {
    const uint channel = gl_WorkGroupID.y;
    const uint stride = gl_NumWorkGroups.x * 256u;
    const uint pixels = uint(pc.width * pc.height);
    if (pc.mode == 1u) {
        FindPeak(channel, stride, pixels);
        return;
    }
    const float inverseScale = pc.mode == 2u ? DoublePhaseInverseScale(uintBitsToFloat(peak[channel])) : 0.0;
    for (uint w = gl_GlobalInvocationID.x; w < pc.words; w += stride) {
        uint packed = 0u;
        for (uint k = 0u; k < 4u; ++k) {
            const uint n = 4u * w + k;
            if (n >= pixels) break;
            bool odd;
            const vec2 v = WindowPixel(channel, n, odd);
            const float arg = FastArg(v.x, v.y);
            const uint bin = pc.mode == 2u ? WrappedPhaseBin(DoublePhaseAt(arg, DoublePhaseNorm(v.x, v.y), inverseScale, odd))
                                           : PhaseBin(arg);
            const uint level = (table[channel * 16384u + bin / 4u] >> (8u * (bin % 4u))) & 0xFFu;
            packed |= level << (8u * k);
        }
        levels[channel * pc.words + w] = packed;
    }
}
