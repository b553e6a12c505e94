#version 460
// AssignAndProject (project/project.cpp) on the GPU, right after the shading: one invocation
// per point reads the position and weight the shading was given and the radiance it wrote
// (shade.rgen's buffers, still on the device), and writes the point's channel (Eq. 2-3, the
// even split), amplitude, phase, NDC position in metres, remapped depth (Eq. 4) and disk
// radius (Eq. 5) by assign_math.h's functions, which the CPU runs too, in the same double
// arithmetic. It also writes the point as the occlusion rays read it (position, culling
// normal, channel: GpuOcclusionPoint), so that they need no upload (docs/gpu.md).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/project/assign_math.h"
#include "holo/splat/occlusion_math.h"
#include "holo/gpu/gpu_rays.h"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { GpuProjectFrame frame; };
layout(std430, set = 0, binding = 1) readonly buffer Points { GpuShadePoint points[]; };
layout(std430, set = 0, binding = 2) readonly buffer Radiance { GpuShadeResult radiance[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Projected { GpuProjectedPoint projected[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Occlusion { GpuOcclusionPoint occlusion[]; };
// Each workgroup's HOLO_PROJECT_LIT and HOLO_PROJECT_INVALID flags, so that the host need not
// read the points to know that one has light and none fails the splat's checks
// (CheckHologramPoints).
layout(std430, set = 0, binding = 5) writeonly buffer Flags { uint flags[]; };

shared uint groupFlags;

dvec3 Vector(double v[3]) { return dvec3(v[0], v[1], v[2]); }

// Point p projected; returns its flags.
uint Project(uint p) {
    const GpuShadePoint point = points[p];
    const float c0 = radiance[p].radiance[0], c1 = radiance[p].radiance[1], c2 = radiance[p].radiance[2];
    const bool even = frame.evenSplit != 0u;
    const uint channel = AssignedChannel(even, c0, c1, c2, uint64_t(p), frame.frame, frame.frameKey);
    // Paper 3.3: perspective from the projection centre with the original depth (camera.h
    // Project: the dot products in the same order).
    const dvec3 q = dvec3(point.position[0], point.position[1], point.position[2]) - Vector(frame.cameraPosition);
    const dvec3 right = Vector(frame.cameraRight), up = Vector(frame.cameraUp), forward = Vector(frame.cameraForward);
    const double viewDepth = q.x * forward.x + q.y * forward.y + q.z * forward.z;
    const double ndcX = NdcAlong(q.x * right.x + q.y * right.y + q.z * right.z, viewDepth, frame.tanHalfFovX);
    const double ndcY = NdcAlong(q.x * up.x + q.y * up.y + q.z * up.z, viewDepth, frame.tanHalfFovY);
    const double depth = RemapDepth(viewDepth, frame.dNear, frame.dFar, frame.dMin, frame.dMax);
    GpuProjectedPoint made;
    made.x = ndcX * frame.halfWidth;
    made.y = ndcY * frame.halfHeight;
    made.depth = depth;
    made.diskRadius = DiskRadius(frame.radiusScale, depth, frame.tanThetaMax[channel]);
    made.amplitude = AssignedAmplitude(even, channel, c0, c1, c2, point.weight);
    made.phase = AssignedPhase(frame.randomPhase != 0u, uint64_t(p), frame.frameKey);
    made.channel = channel;
    made.padding = 0u;
    projected[p] = made;
    // The occlusion rays' point (vulkan_rays.cpp packs the same on the host: OcclusionNormal).
    float nx, ny, nz;
    CullingNormal(point.normal[0], point.normal[1], point.normal[2], point.geometricNormal[0],
                  point.geometricNormal[1], point.geometricNormal[2], nx, ny, nz);
    for (int k = 0; k < 3; ++k) occlusion[p].position[k] = point.position[k];
    occlusion[p].normal[0] = nx;
    occlusion[p].normal[1] = ny;
    occlusion[p].normal[2] = nz;
    occlusion[p].channel = min(channel, 2u);
    occlusion[p].padding = 0u;
    // CheckHologramPoints's checks (the channel is 0, 1 or 2 by construction).
    const bool invalid = isnan(made.x) || isinf(made.x) || isnan(made.y) || isinf(made.y) || !(made.depth >= 0.0) ||
                         isinf(made.depth) || isnan(made.amplitude) || isinf(made.amplitude) || isnan(made.phase) ||
                         isinf(made.phase);
    return (made.amplitude > 0.0 ? HOLO_PROJECT_LIT : 0u) | (invalid ? HOLO_PROJECT_INVALID : 0u);
}

void main() {
    const uint p = gl_WorkGroupID.y * frame.launchWidth + gl_GlobalInvocationID.x;
    const bool inside = gl_GlobalInvocationID.x < frame.launchWidth && p < frame.count;
    if (gl_LocalInvocationID.x == 0u) groupFlags = 0u;
    barrier();
    if (inside) atomicOr(groupFlags, Project(p));
    barrier();
    if (gl_LocalInvocationID.x == 0u) flags[gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x] = groupFlags;
}
