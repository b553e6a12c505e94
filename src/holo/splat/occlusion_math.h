// The per-segment maths of the occlusion rays (occlusion.h, paper 3.4) in the common subset
// of C++20 and GLSL 4.50, shared by the CPU's ComputeSegmentMasks and the GPU's ray
// generation shader (gpu/shaders/occlusion.rgen), so that both cast the same rays: which
// random stream a segment draws from, where its jittered aperture location lies, the
// own-surface cull, the origin bias and the ray's extent; and the visibility weight of a
// mask, shared by the CPU's ApplyVisibilityWeights and the splat's preparation on the device
// (gpu/shaders/prepare.comp). Only what both languages accept goes here (fragment_math.h
// explains the macros); vectors are passed as components.
#ifndef HOLO_SPLAT_OCCLUSION_MATH_H
#define HOLO_SPLAT_OCCLUSION_MATH_H

#ifdef __cplusplus
#include <bit>
#include <cmath>
#include <cstdint>
#define HOLO_OCCLUSION_FN inline
#define HOLO_F64_BITS(high, low) std::bit_cast<double>((uint64_t(high) << 32) | uint64_t(low))
#define HOLO_OCCLUSION_OUT(type) type&
#define HOLO_OCCLUSION_SQRT(x) std::sqrt(x)
#define HOLO_OCCLUSION_MASK uint16_t
#define HOLO_OCCLUSION_BIT_COUNT(mask) std::popcount(mask)
namespace holo {
#else
#define HOLO_OCCLUSION_FN
#define HOLO_F64_BITS(high, low) packDouble2x32(uvec2(low, high))
#define HOLO_OCCLUSION_OUT(type) out type
#define HOLO_OCCLUSION_SQRT(x) sqrt(x)
#define HOLO_OCCLUSION_MASK uint
#define HOLO_OCCLUSION_BIT_COUNT(mask) bitCount(mask)
#endif

// Segments per disk (kDiskSegments in psf.h).
#define HOLO_OCCLUSION_SEGMENTS 16
// 2 pi / 16 in double, by its bits (a double literal needs an LF suffix in GLSL that C++
// cannot read): 0.39269908169872414.
#define HOLO_OCCLUSION_SEGMENT_ANGLE HOLO_F64_BITS(0x3fd921fbu, 0x54442d18u)
// Occlusion rays stop this short of their aperture location (in units of their length).
#define HOLO_OCCLUSION_T_FAR (1.0f - 1e-4f)

// Ray index of segment `segment` of point `point`: its random stream (RandomPurpose::Occlusion).
HOLO_OCCLUSION_FN uint64_t OcclusionRayIndex(uint64_t point, int segment) {
    return point * uint64_t(HOLO_OCCLUSION_SEGMENTS) + uint64_t(segment);
}

// Polar coordinates, in the camera plane, of segment `segment`'s aperture location for the
// jitter (u, v) in [0, 1)^2 within a cone of radius `coneRadius`: radius coneRadius sqrt(u),
// angle (segment + v) 2 pi / 16 from the camera's right towards its up.
HOLO_OCCLUSION_FN double SegmentApertureRadius(double coneRadius, double u) {
    return coneRadius * HOLO_OCCLUSION_SQRT(u);
}
HOLO_OCCLUSION_FN double SegmentApertureAngle(int segment, double v) {
    return (double(segment) + v) * HOLO_OCCLUSION_SEGMENT_ANGLE;
}

// The normal that culls a point's segments: its geometric normal (gx, gy, gz) where it has
// one (not all zero), else its shading normal (sx, sy, sz).
HOLO_OCCLUSION_FN void CullingNormal(float sx, float sy, float sz, float gx, float gy, float gz,
                                     HOLO_OCCLUSION_OUT(float) nx, HOLO_OCCLUSION_OUT(float) ny,
                                     HOLO_OCCLUSION_OUT(float) nz) {
    const bool geometric = gx != 0.0f || gy != 0.0f || gz != 0.0f;
    nx = geometric ? gx : sx;
    ny = geometric ? gy : sy;
    nz = geometric ? gz : sz;
}

// The flat surface hides what lies behind its face: true when the aperture location, at
// (dx, dy, dz) from the point, lies in front of the face of normal (nx, ny, nz).
HOLO_OCCLUSION_FN bool FacesAperture(float dx, float dy, float dz, float nx, float ny, float nz) {
    return dx * nx + dy * ny + dz * nz > 0.0f;
}

// The ray from the point (px, py, pz), biased along its normal by `bias`, to the aperture
// location (tx, ty, tz): origin o and unnormalised direction d (t in [0, HOLO_OCCLUSION_T_FAR]).
HOLO_OCCLUSION_FN void OcclusionRay(float px, float py, float pz, float nx, float ny, float nz, float bias,
                                    float tx, float ty, float tz, HOLO_OCCLUSION_OUT(float) ox,
                                    HOLO_OCCLUSION_OUT(float) oy, HOLO_OCCLUSION_OUT(float) oz,
                                    HOLO_OCCLUSION_OUT(float) dx, HOLO_OCCLUSION_OUT(float) dy,
                                    HOLO_OCCLUSION_OUT(float) dz) {
    ox = px + bias * nx;
    oy = py + bias * ny;
    oz = pz + bias * nz;
    dx = tx - ox;
    dy = ty - oy;
    dz = tz - oz;
}

// sqrt(16 / v) for a mask with v of the 16 segments visible (v >= 1); 0 for v = 0 (the point
// shows nowhere). Scatterers that sample the aperture (raycast, viewports:K) find a surface
// that a fraction f of the aperture sees with a density proportional to f; an eye within that
// fraction should see it at full brightness, so its intensity is weighted by 1 / f, estimated
// by 16 / v. In double, rounded to float: for each of the 16 values of v this is the float
// sqrt(16.0f / v) to the bit (occlusion_test.cpp checks every mask), and none lies within
// 7e5 double ulps of a float rounding boundary, so a device whose double division and sqrt
// are a few ulps off (GLSL does not ask them to be correctly rounded, nor the float ones)
// still gives the same float.
HOLO_OCCLUSION_FN float VisibilityWeight(HOLO_OCCLUSION_MASK mask) {
    const int visible = HOLO_OCCLUSION_BIT_COUNT(mask);
    return visible > 0 ? float(HOLO_OCCLUSION_SQRT(double(HOLO_OCCLUSION_SEGMENTS) / double(visible))) : 0.0f;
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_OCCLUSION_FN
#undef HOLO_OCCLUSION_OUT
#undef HOLO_OCCLUSION_SQRT
#undef HOLO_OCCLUSION_MASK
#undef HOLO_OCCLUSION_BIT_COUNT

#endif  // HOLO_SPLAT_OCCLUSION_MATH_H
