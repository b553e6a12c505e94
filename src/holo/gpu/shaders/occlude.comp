#version 460
// The occlusion rays of occlusion.rgen cast with ray queries from a compute kernel
// (VK_KHR_ray_query, docs/gpu.md "Rays"): the same rays and masks (occlusion_mask.glsl), one
// invocation per point, for devices that offer ray queries where they run faster than the
// ray-tracing pipeline.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform accelerationStructureEXT scene;
#include "holo/gpu/shaders/occlusion_mask.glsl"

bool SegmentBlocked(vec3 origin, vec3 direction) {
    rayQueryEXT query;
    rayQueryInitializeEXT(query, scene, gl_RayFlagsOpaqueEXT | gl_RayFlagsTerminateOnFirstHitEXT, 0xff, origin, 0.0,
                          direction, HOLO_OCCLUSION_T_FAR);
    while (rayQueryProceedEXT(query)) {
    }
    return rayQueryGetIntersectionTypeEXT(query, true) != gl_RayQueryCommittedIntersectionNoneEXT;
}


void main() {
    const uint p = gl_WorkGroupID.y * frame.launchWidth + gl_GlobalInvocationID.x;
    if (gl_GlobalInvocationID.x >= frame.launchWidth || p >= frame.count) return;
    StoreMask(p, OcclusionMask(p));
}
