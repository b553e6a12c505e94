#version 450
// The recording planes' spectra summed in the frequency domain (pipeline/hologram.cpp
// PropagatePlanesToSlm, propagate/asm.cpp AccumulateSpectrum): for each of the `count` values
// n of one set of three channel planes,
//   sum[n] = (first ? 0 : sum[n]) + sum over k < terms of spectrum[k stride + n] transfer[offset + k stride + n],
// each product in the CPU's operation order, the terms added in plane order. `sum` may be
// `spectrum` itself (the planes' own buffer: plane 0's slot receives the sum).
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer Spectrum { vec2 spectrum[]; };
layout(std430, set = 0, binding = 1) readonly buffer Transfer { vec2 transfer[]; };
layout(std430, set = 0, binding = 2) buffer Sum { vec2 sum[]; };
layout(push_constant) uniform Push {
    uint count;           // values in one set of three planes
    uint terms;           // planes summed in this pass
    uint stride;          // values between plane k and k + 1 of a channel
    uint transferOffset;  // where this pass's transfer functions start
    uint first;           // 1: the sum starts here
} pc;

void main() {
    const uint step = gl_NumWorkGroups.x * 256u;
    for (uint n = gl_GlobalInvocationID.x; n < pc.count; n += step) {
        vec2 total = pc.first != 0u ? vec2(0.0) : sum[n];
        for (uint k = 0u; k < pc.terms; ++k) {
            const vec2 a = spectrum[k * pc.stride + n], h = transfer[pc.transferOffset + k * pc.stride + n];
            total += vec2(a.x * h.x - a.y * h.y, a.x * h.y + a.y * h.x);
        }
        sum[n] = total;
    }
}
