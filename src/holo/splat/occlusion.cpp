#include "holo/splat/occlusion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>

#include "holo/util/error.h"
#include "holo/util/huge_pages.h"
#include "holo/util/random.h"

namespace holo {

std::array<double, 3> OcclusionConeRadii(const SlmSpec& slm, double radiusScale) {
    std::array<double, 3> radii;
    for (int c = 0; c < kChannels; ++c) radii[c] = radiusScale * slm.TanThetaMax(c);
    return radii;
}

void OcclusionNormal(const ScenePoints& points, std::size_t p, bool geometric, float& nx, float& ny, float& nz) {
    nx = points.normal[0][p], ny = points.normal[1][p], nz = points.normal[2][p];
    if (!geometric) return;
    const float gx = points.geometricNormal[0][p], gy = points.geometricNormal[1][p], gz = points.geometricNormal[2][p];
    if (gx != 0.0f || gy != 0.0f || gz != 0.0f) nx = gx, ny = gy, nz = gz;
}

std::array<double, 3> OcclusionCones(const Camera& camera, const OcclusionSettings& settings) {
    std::array<double, 3> cone = settings.coneRadius;
    for (double& c : cone)
        if (!(c > 0.0)) c = camera.lensRadius;
    return cone;
}

OcclusionStats CountOcclusion(std::span<const uint16_t> masks) {
    OcclusionStats stats;
    stats.rays = uint64_t(masks.size()) * kDiskSegments;
    for (uint16_t mask : masks) stats.segmentsCulled += uint64_t(kDiskSegments - std::popcount(mask));
    return stats;
}

OcclusionStats ComputeSegmentMasks(const RayTracer& tracer, const Camera& camera, const ScenePoints& points,
                                   const uint8_t* channels, const OcclusionSettings& settings,
                                   std::vector<uint16_t>& masks) {
    const std::size_t n = points.size();
    masks.assign(n, kAllSegments);
    // Reused per thread across frames (128 MB at 4e6 points: fresh pages cost a fault each);
    // through references, which the parallel lambda below captures.
    static thread_local AlignedVector<uint8_t> occludedStore, selfStore;
    AlignedVector<uint8_t>& occluded = occludedStore;
    ResizeOnHugePages(occluded, n * kDiskSegments);
    const FrameRandom random{settings.seed, settings.frame};
    // Ray i is segment i % 16 of point i / 16. A segment whose aperture location lies behind
    // the point's surface gets a zero-length ray (never occluded by the scene) and is marked
    // culled through `selfOccluded`.
    AlignedVector<uint8_t>& selfOccluded = selfStore;
    ResizeOnHugePages(selfOccluded, n * kDiskSegments);
    std::fill(selfOccluded.begin(), selfOccluded.end(), uint8_t(0));
    const std::array<double, 3> cone = OcclusionCones(camera, settings);
    const bool geometric = points.geometricNormal[0].size() == n;
    tracer.OccludedEach(
        n * kDiskSegments,
        [&](std::size_t i, Ray& ray) {
            const std::size_t p = i / kDiskSegments;
            const int segment = int(i % kDiskSegments);
            const uint64_t bits = random.Bits(i, RandomPurpose::Occlusion);
            const int channel = channels ? std::min<int>(channels[p], kChannels - 1) : 0;
            const Vec3 target = SegmentApertureLocation(camera, cone[channel], segment, double(UnitFloatHigh(bits)),
                                                        double(UnitFloatLow(bits)));
            float nx, ny, nz;
            OcclusionNormal(points, p, geometric, nx, ny, nz);
            const float px = points.position[0][p], py = points.position[1][p], pz = points.position[2][p];
            const float tx = float(target.x), ty = float(target.y), tz = float(target.z);
            if (!FacesAperture(tx - px, ty - py, tz - pz, nx, ny, nz)) {
                selfOccluded[i] = 1;
                ray = Ray{px, py, pz, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
                return;
            }
            // Direction to the aperture from the biased origin, stopping just short of it.
            ray.tNear = 0.0f;
            ray.tFar = HOLO_OCCLUSION_T_FAR;
            OcclusionRay(px, py, pz, nx, ny, nz, settings.bias, tx, ty, tz, ray.ox, ray.oy, ray.oz, ray.dx, ray.dy,
                         ray.dz);
        },
        occluded.data());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            uint16_t mask = 0;
            for (int s = 0; s < kDiskSegments; ++s) {
                const std::size_t i = p * kDiskSegments + s;
                if (!occluded[i] && !selfOccluded[i]) mask |= uint16_t(1u << s);
            }
            masks[p] = mask;
        }
    });
    return CountOcclusion(masks);
}

void ApplyVisibilityWeights(const std::vector<uint16_t>& masks, std::vector<float>& amplitude) {
    HOLO_CHECK(masks.size() == amplitude.size());
    for (std::size_t i = 0; i < masks.size(); ++i) amplitude[i] *= VisibilityWeight(masks[i]);
}

}  // namespace holo
