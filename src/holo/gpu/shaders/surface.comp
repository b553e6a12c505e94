#version 460
// The raycast scatterer's primary hits made into surface points on the GPU, kept in sample
// order with the misses dropped (scatter.cpp Raycast: StoreHit, then Compact; the gbuffer's
// samples each take a pixel of its view first, GpuSurfaceFrame::pixels; viewports:K's views
// keep every pixel, a miss as a zero point, GpuSurfaceFrame::dense), so that they
// need not come back to the host to become points and go up again to be shaded. Two passes
// of 256 samples a workgroup, scan.comp between them:
//  0  each workgroup counts its hits into groupCounts[g];
//  1  each hit's slot is its workgroup's start (groupOffsets, scan.comp's exclusive sums)
//     plus the hits before it in the workgroup; there the point is written as the shading
//     reads it (GpuShadePoint, twice: the device's copy and the host's) with the rest the
//     host's ScenePoints keep (GpuSurfaceExtra): scene/surface_math.h's position, normals
//     turned to the eye, and albedo (base colour x bilinear sRGB texture x vertex colour),
//     the functions the CPU runs too.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/util/random_math.h"
#include "holo/gpu/gpu_rays.h"

layout(local_size_x = HOLO_SURFACE_GROUP) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { GpuSurfaceFrame frame; };
layout(std430, set = 0, binding = 1) readonly buffer Samples { GpuPrimarySample samples[]; };
layout(std430, set = 0, binding = 2) writeonly buffer GroupCounts { uint groupCounts[]; };
layout(std430, set = 0, binding = 3) readonly buffer GroupOffsets { uint groupOffsets[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Points { GpuShadePoint points[]; };
layout(std430, set = 0, binding = 5) writeonly buffer HostPoints { GpuShadePoint hostPoints[]; };
layout(std430, set = 0, binding = 6) writeonly buffer Extras { GpuSurfaceExtra extras[]; };
layout(std430, set = 0, binding = 7) readonly buffer Vertices { float vertices[]; };
layout(std430, set = 0, binding = 8) readonly buffer Triangles { uint triangles[]; };
layout(std430, set = 0, binding = 9) readonly buffer Materials { GpuMaterial materials[]; };
layout(std430, set = 0, binding = 10) readonly buffer Texels { uint texels[]; };

layout(push_constant) uniform Push { uint pass; } pc;

#define HOLO_TEXEL(b) ((texels[(b) >> 2u] >> (((b) & 3u) * 8u)) & 0xffu)
#define HOLO_TO_LINEAR(code) frame.toLinear[code]
#include "holo/scene/surface_math.h"

shared uint hits[HOLO_SURFACE_GROUP];

// The three vertices' `width` floats of the attribute that starts at `at` (vertex i at
// at + width i), interpolated at (b1, b2) in float.
float Interpolated(uint at, uint width, uint k, uvec3 tri, float b1, float b2) {
    return InterpolateFloat(b1, b2, vertices[at + width * tri.x + k], vertices[at + width * tri.y + k],
                            vertices[at + width * tri.z + k]);
}

// The hit `s` as the host's StoreHit makes it: position, normals turned to the eye, albedo
// (scene.cpp SurfaceAt, AlbedoAt, scatter.cpp StoreSurface), and its view depth.
void SurfacePointOf(GpuPrimarySample s, inout GpuShadePoint point, out float viewDepth) {
    const uint triangle = s.hit.primitive;
    const uvec3 tri = uvec3(triangles[3u * triangle], triangles[3u * triangle + 1u], triangles[3u * triangle + 2u]);
    float v[9], n[9];
    for (uint j = 0u; j < 3u; ++j)
        for (uint k = 0u; k < 3u; ++k) {
            v[3u * j + k] = vertices[3u * tri[j] + k];
            n[3u * j + k] = vertices[frame.normalsAt + 3u * tri[j] + k];
        }
    const float b1 = s.hit.u, b2 = s.hit.v;
    double position[3], geometric[3], shading[3];
    SurfaceGeometry(v, n, b1, b2, position, geometric, shading);
    double view[3];
    for (int k = 0; k < 3; ++k) view[k] = double(s.direction[k]);
    FacingNormals(view, geometric, shading);

    // scene.cpp AlbedoAt.
    const GpuMaterial material = materials[triangles[frame.materialsAt + triangle]];
    float albedo[3];
    for (int c = 0; c < 3; ++c) albedo[c] = material.baseColor[c];
    if (material.texture >= 0 && frame.uvsAt != HOLO_SURFACE_NONE) {
        const float u = Interpolated(frame.uvsAt, 2u, 0u, tri, b1, b2);
        const float w = Interpolated(frame.uvsAt, 2u, 1u, tri, b1, b2);
        float texel[3];
        SampleTextureLinear(material.width, material.height, material.first, u, w, texel);
        for (int c = 0; c < 3; ++c) albedo[c] *= texel[c];
    }
    if (frame.colorsAt != HOLO_SURFACE_NONE)
        for (uint c = 0u; c < 3u; ++c) albedo[c] *= Interpolated(frame.colorsAt, 3u, c, tri, b1, b2);

    for (int k = 0; k < 3; ++k) {
        point.position[k] = float(position[k]);
        point.normal[k] = float(shading[k]);
        point.albedo[k] = albedo[k];
        point.geometricNormal[k] = float(geometric[k]);
    }
    // The view depth (position - camera position) . forward in double.
    double depth = 0.0;
    for (int k = 0; k < 3; ++k) depth += (position[k] - frame.cameraPosition[k]) * frame.cameraForward[k];
    viewDepth = float(depth);
}

void main() {
    const uint t = gl_LocalInvocationID.x;
    const uint g = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    const uint i = g * uint(HOLO_SURFACE_GROUP) + t;
    // The gbuffer's samples take their pixels (scatter.cpp Gbuffer); else sample i is ray i.
    const uint source = i < frame.count && frame.pixels != 0u
                            ? uint(UniformIndexOf(RandomIndexBits(frame.frameKey, uint64_t(i),
                                                                  uint64_t(HOLO_PURPOSE_GBUFFER_PIXEL)),
                                                  uint64_t(frame.pixels)))
                            : i;
    const bool hit = i < frame.count && samples[source].hit.primitive != 0xffffffffu;

    // Inclusive prefix counts of the workgroup's hits (Hillis-Steele in shared memory).
    hits[t] = hit ? 1u : 0u;
    barrier();
    for (uint step = 1u; step < uint(HOLO_SURFACE_GROUP); step <<= 1u) {
        const uint add = t >= step ? hits[t - step] : 0u;
        barrier();
        hits[t] += add;
        barrier();
    }
    if (pc.pass == 0u) {
        if (t == 0u) groupCounts[g] = hits[HOLO_SURFACE_GROUP - 1];
        return;
    }
    // viewports:K keeps its misses, as points with no surface (scatter.cpp StoreMiss).
    if (i >= frame.count || (!hit && frame.dense == 0u)) return;
    const uint slot = frame.dense != 0u ? i : groupOffsets[g] + hits[t] - 1u;
    const GpuPrimarySample s = samples[source];
    GpuShadePoint point;
    for (int k = 0; k < 3; ++k) {
        point.position[k] = 0.0;
        point.normal[k] = 0.0;
        point.albedo[k] = 0.0;
        point.geometricNormal[k] = 0.0;
    }
    point.weight = s.weight;
    point.padding = 0u;
    float depth = 0.0;
    if (hit) SurfacePointOf(s, point, depth);
    points[slot] = point;
    if (frame.hostCopy == 0u) return;
    hostPoints[slot] = point;
    GpuSurfaceExtra extra;
    extra.ndcX = s.ndcX;
    extra.ndcY = s.ndcY;
    extra.lensX = s.lensX;
    extra.lensY = s.lensY;
    extra.viewDepth = depth;
    extras[slot] = extra;
}
