// The body of the occlusion rays shared by the ray-tracing pipeline (occlusion.rgen) and the
// ray-query kernel (occlude.comp): the frame's bindings, and the mask of one point's visible
// segments, from splat/occlusion.cpp ComputeSegmentMasks's formulas. The random stream, the
// aperture location, the own-surface cull, the origin bias and the ray's extent are
// occlusion_math.h's and random_math.h's, which the CPU runs too; the cosine and sine of the
// segment angle are taken in float here (GLSL has no double-precision trigonometry), which
// moves the aperture location by ~1e-7 of the cone. The including shader declares binding 0,
// the scene, and defines SegmentBlocked.
#include "holo/util/random_math.h"
#include "holo/splat/occlusion_math.h"
#include "holo/gpu/gpu_rays.h"

layout(std430, set = 0, binding = 1) readonly buffer Frame { GpuOcclusionFrame frame; };
layout(std430, set = 0, binding = 2) readonly buffer Points { GpuOcclusionPoint points[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Masks { uint masks[]; };
// The culled segments, HOLO_CULLED_WORDS words (zeroed before the launch).
layout(std430, set = 0, binding = 4) buffer Culled { uint culled[]; };

// Whether the ray origin + t direction, t in [0, HOLO_OCCLUSION_T_FAR], hits the scene.
bool SegmentBlocked(vec3 origin, vec3 direction);

uint OcclusionMask(uint p) {
    const GpuOcclusionPoint point = points[p];
    const float px = point.position[0], py = point.position[1], pz = point.position[2];
    const float nx = point.normal[0], ny = point.normal[1], nz = point.normal[2];
    const double cone = frame.coneRadius[min(point.channel, 2u)];
    const dvec3 position = dvec3(frame.cameraPosition[0], frame.cameraPosition[1], frame.cameraPosition[2]);
    const dvec3 right = dvec3(frame.cameraRight[0], frame.cameraRight[1], frame.cameraRight[2]);
    const dvec3 up = dvec3(frame.cameraUp[0], frame.cameraUp[1], frame.cameraUp[2]);
    uint mask = 0u;
    for (int s = 0; s < HOLO_OCCLUSION_SEGMENTS; ++s) {
        const uint64_t bits = RandomIndexBits(frame.frameKey, OcclusionRayIndex(uint64_t(p), s), frame.purpose);
        const double radius = SegmentApertureRadius(cone, double(UnitFloatHigh(bits)));
        const float angle = float(SegmentApertureAngle(s, double(UnitFloatLow(bits))));
        const dvec3 target = position + (radius * double(cos(angle))) * right + (radius * double(sin(angle))) * up;
        const float tx = float(target.x), ty = float(target.y), tz = float(target.z);
        if (!FacesAperture(tx - px, ty - py, tz - pz, nx, ny, nz)) continue;  // behind its own face
        float ox, oy, oz, dx, dy, dz;
        OcclusionRay(px, py, pz, nx, ny, nz, frame.bias, tx, ty, tz, ox, oy, oz, dx, dy, dz);
        if (!SegmentBlocked(vec3(ox, oy, oz), vec3(dx, dy, dz))) mask |= 1u << s;
    }
    return mask;
}

// Point p's mask into the masks, its culled segments into their word.
void StoreMask(uint p, uint mask) {
    masks[p] = mask;
    const uint hidden = uint(HOLO_OCCLUSION_SEGMENTS) - uint(bitCount(mask));
    if (hidden != 0u) atomicAdd(culled[p % uint(HOLO_CULLED_WORDS)], hidden);
}
