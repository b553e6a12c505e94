#version 450
// Phase-only encoding of the SLM window of each channel's propagated WRP (encode/phase.h):
// arg by FastArg, its LUT bin by PhaseBin, the level from the channel's 65536-entry table.
// Four levels per uint, so the read-back is the 8-bit maps themselves.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer Field { vec2 field[]; };  // 3 WRP planes
layout(std430, set = 0, binding = 1) readonly buffer Table { uint table[]; };  // 3 x 65536 levels, packed
layout(std430, set = 0, binding = 2) writeonly buffer Levels { uint levels[]; };  // 3 x words
layout(push_constant) uniform Push {
    int gridWidth;
    uint planeStride;  // grid pixels per channel
    int windowX, windowY, width, height;
    uint words;  // ceil(width * height / 4): uints per channel
    float binsPerRadian;  // encode/phase.h detail::kBinsPerRadian, from the host
} pc;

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

void main() {
    const uint channel = gl_WorkGroupID.y;
    const uint stride = gl_NumWorkGroups.x * 256u;
    const uint pixels = uint(pc.width * pc.height);
    for (uint w = gl_GlobalInvocationID.x; w < pc.words; w += stride) {
        uint packed = 0u;
        for (uint k = 0u; k < 4u; ++k) {
            const uint n = 4u * w + k;
            if (n >= pixels) break;
            const int i = int(n % uint(pc.width)), j = int(n / uint(pc.width));
            const vec2 v = field[channel * pc.planeStride + uint((j + pc.windowY) * pc.gridWidth + i + pc.windowX)];
            const uint bin = PhaseBin(FastArg(v.x, v.y));
            const uint level = (table[channel * 16384u + bin / 4u] >> (8u * (bin % 4u))) & 0xFFu;
            packed |= level << (8u * k);
        }
        levels[channel * pc.words + w] = packed;
    }
}
