#version 450
// Progressive accumulation (the C++ API's refine, holo view's refinement): the recording
// planes are linear in the points, so this batch's planes are added to the running sum and
// the sum is what propagates: total[n] = (first ? 0 : total[n]) + planes[n]; planes[n] = total[n].
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer Planes { vec2 planes[]; };
layout(std430, set = 0, binding = 1) buffer Total { vec2 total[]; };
layout(push_constant) uniform Push { uint count; uint first; } pc;

void main() {
    const uint step = gl_NumWorkGroups.x * 256u;
    for (uint n = gl_GlobalInvocationID.x; n < pc.count; n += step) {
        const vec2 sum = pc.first != 0u ? planes[n] : total[n] + planes[n];
        total[n] = sum;
        planes[n] = sum;
    }
}
