#version 460
// The closest hit of an intersect.rgen ray: its t, barycentrics and triangle.
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/gpu/gpu_rays.h"

layout(location = 0) rayPayloadInEXT GpuHit hit;
hitAttributeEXT vec2 barycentrics;

void main() {
    hit.t = gl_HitTEXT;
    hit.u = barycentrics.x;
    hit.v = barycentrics.y;
    hit.primitive = uint(gl_PrimitiveID);
}
