// Occlusion of disk segments (paper 3.4, DESIGN.md "Occlusion"). Each point's disk on the
// WRP is split into 16 angular segments. A WRP offset (rho, phi) from the point's centre is
// light leaving the point at tan(alpha) = rho / d', towards the camera-plane location at polar
// coordinates (rho / d', phi) (image plane at unit distance), that is
// ((rho / rho_max) r tan(theta_k), phi): each channel k and radius scale r has its own cone,
// inside the circle of confusion r_c = tan(theta_max) of the widest channel. For segment s one
// occlusion ray goes from the point, in scene space, towards such a location drawn uniformly
// within the segment's sector of the point's own cone (the paper's jittered start, so that
// with enough points the visibility converges); when the ray is blocked, the segment
// contributes nothing. A segment whose aperture location lies behind the point's own surface
// (its geometric normal) is occluded by that surface.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "holo/core/slm.h"
#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"
#include "holo/scene/ray_tracer.h"
#include "holo/splat/occlusion_math.h"
#include "holo/splat/psf.h"

namespace holo {

struct OcclusionSettings {
    uint64_t seed = 1;
    uint64_t frame = 0;
    // The cone radius per channel in the camera plane (image plane at unit distance):
    // r tan(theta_k), the disk edge's direction (DESIGN.md "Occlusion"). Zero: the camera's
    // circle of confusion r_c for every channel.
    std::array<double, 3> coneRadius{0.0, 0.0, 0.0};
    float bias = 1e-4f;  // ray origins leave the surface along the normal by this much (scene units)
};

struct OcclusionStats {
    uint64_t rays = 0;            // occlusion rays cast
    uint64_t segmentsCulled = 0;  // segments found occluded (by the scene or the point's own surface)
};

// The aperture location (scene space) of segment `segment` for the jitter (u, v) in [0, 1)^2
// within a cone of radius `coneRadius` (camera plane, image plane at unit distance): radius
// coneRadius sqrt(u), angle (segment + v) 2 pi / 16 counter-clockwise from the camera's right
// (hologram +x) towards its up (hologram +y).
// The formulas are occlusion_math.h's, which the GPU's ray generation shader shares.
inline Vec3 SegmentApertureLocation(const Camera& camera, double coneRadius, int segment, double u, double v) {
    return LensPointPolar(camera, SegmentApertureRadius(coneRadius, u), SegmentApertureAngle(segment, v));
}
// The 16 segments' aperture locations of one point, SegmentApertureLocation(camera, coneRadius,
// s, u[s], v[s]) rounded to float, in SIMD lanes (aperture_targets.cpp): equal to the scalar
// ones but where a 3-ulp difference of the double sine or cosine crosses a float rounding
// boundary.
void SegmentApertureTargets(const Camera& camera, double coneRadius, const float* u, const float* v, float* tx,
                            float* ty, float* tz);
static_assert(HOLO_OCCLUSION_SEGMENTS == kDiskSegments);
static_assert(HOLO_OCCLUSION_SEGMENT_ANGLE == kTwoPi / kDiskSegments);

// The cone radii r tan(theta_k) of the three channels (OcclusionSettings::coneRadius).
std::array<double, 3> OcclusionConeRadii(const SlmSpec& slm, double radiusScale);

// The normal whose face culls point p's segments: the geometric normal where the points have
// one (`geometric`) and it is nonzero, else the shading normal.
void OcclusionNormal(const ScenePoints& points, std::size_t p, bool geometric, float& nx, float& ny, float& nz);
// settings.coneRadius with each unset (zero) radius replaced by the camera's lens radius.
std::array<double, 3> OcclusionCones(const Camera& camera, const OcclusionSettings& settings);
// The rays (16 per mask) and the segments culled, counted from the masks.
OcclusionStats CountOcclusion(std::span<const uint16_t> masks);

// Per point (indexed like `points`), the mask of visible segments: bit s set when segment s
// is visible. `channels` (indexed alike) picks each point's cone; nullptr: channel 0's.
// `masks` is resized to points.size().
OcclusionStats ComputeSegmentMasks(const RayTracer& tracer, const Camera& camera, const ScenePoints& points,
                                   const uint8_t* channels, const OcclusionSettings& settings,
                                   std::vector<uint16_t>& masks);

// amplitude[i] *= VisibilityWeight(masks[i]) (occlusion_math.h, which the splat's
// preparation on the device shares) for every point, in float.
void ApplyVisibilityWeights(const std::vector<uint16_t>& masks, std::span<float> amplitude);

}  // namespace holo
