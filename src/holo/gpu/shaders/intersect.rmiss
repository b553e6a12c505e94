#version 460
// An intersect.rgen ray that hits nothing keeps the miss its generation wrote.
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/gpu/gpu_rays.h"

layout(location = 0) rayPayloadInEXT GpuHit hit;

void main() {}
