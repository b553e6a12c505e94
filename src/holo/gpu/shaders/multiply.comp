#version 450
// The angular spectrum's transfer function applied in place (propagate/asm.cpp Multiply):
// spectrum[n] *= transfer[n] over the three channels' planes, the transfer functions built
// by the CPU's own TransferValue in double and kept on the device.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) buffer Spectrum { vec2 spectrum[]; };
layout(std430, set = 0, binding = 1) readonly buffer Transfer { vec2 transfer[]; };
layout(push_constant) uniform Push { uint count; } pc;

void main() {
    const uint stride = gl_NumWorkGroups.x * 256u;
    for (uint n = gl_GlobalInvocationID.x; n < pc.count; n += stride) {
        const vec2 a = spectrum[n], h = transfer[n];
        spectrum[n] = vec2(a.x * h.x - a.y * h.y, a.x * h.y + a.y * h.x);
    }
}
