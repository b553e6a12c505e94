#include "holo/splat/occlusion.h"

#include <algorithm>
#include <bit>

#include "holo/util/error.h"
#include "holo/util/random.h"

namespace holo {

std::array<double, 3> OcclusionConeRadii(const SlmSpec& slm, double radiusScale) {
    std::array<double, 3> radii;
    for (int c = 0; c < kChannels; ++c) radii[c] = radiusScale * slm.TanThetaMax(c);
    return radii;
}

OcclusionStats ComputeSegmentMasks(const RayTracer& tracer, const Camera& camera, const ScenePoints& points,
                                   const uint8_t* channels, const OcclusionSettings& settings,
                                   std::vector<uint16_t>& masks) {
    const std::size_t n = points.size();
    masks.assign(n, kAllSegments);
    // Reused per thread across frames (128 MB at 4e6 points: fresh pages cost a fault each);
    // through references, which the parallel lambda below captures.
    static thread_local std::vector<uint8_t> occludedStore, selfStore;
    std::vector<uint8_t>& occluded = occludedStore;
    occluded.resize(n * kDiskSegments);
    const FrameRandom random{settings.seed, settings.frame};
    // Ray i is segment i % 16 of point i / 16. A segment whose aperture location lies behind
    // the point's surface gets a zero-length ray (never occluded by the scene) and is marked
    // culled through `selfOccluded`.
    std::vector<uint8_t>& selfOccluded = selfStore;
    selfOccluded.assign(n * kDiskSegments, 0);
    std::array<double, 3> cone = settings.coneRadius;
    for (double& c : cone)
        if (!(c > 0.0)) c = camera.lensRadius;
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
            // The flat surface hides what lies behind its face: the geometric normal (the
            // interpolated shading normal can tilt towards aperture parts the face cannot see).
            float nx = points.normal[0][p], ny = points.normal[1][p], nz = points.normal[2][p];
            if (geometric) {
                const float gx = points.geometricNormal[0][p], gy = points.geometricNormal[1][p],
                            gz = points.geometricNormal[2][p];
                if (gx != 0.0f || gy != 0.0f || gz != 0.0f) nx = gx, ny = gy, nz = gz;
            }
            const float px = points.position[0][p], py = points.position[1][p], pz = points.position[2][p];
            const float dx = float(target.x) - px, dy = float(target.y) - py, dz = float(target.z) - pz;
            if (!(dx * nx + dy * ny + dz * nz > 0.0f)) {
                selfOccluded[i] = 1;
                ray = Ray{px, py, pz, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
                return;
            }
            const float ox = px + settings.bias * nx, oy = py + settings.bias * ny, oz = pz + settings.bias * nz;
            // Direction to the aperture from the biased origin, stopping just short of it.
            ray = Ray{ox, oy, oz, float(target.x) - ox, float(target.y) - oy, float(target.z) - oz, 0.0f,
                      1.0f - 1e-4f};
        },
        occluded.data());
    OcclusionStats stats;
    stats.rays = uint64_t(n) * kDiskSegments;
    for (std::size_t p = 0; p < n; ++p) {
        uint16_t mask = 0;
        for (int s = 0; s < kDiskSegments; ++s) {
            const std::size_t i = p * kDiskSegments + s;
            if (!occluded[i] && !selfOccluded[i]) mask |= uint16_t(1u << s);
        }
        masks[p] = mask;
        stats.segmentsCulled += uint64_t(kDiskSegments - std::popcount(mask));
    }
    return stats;
}

void ApplyVisibilityWeights(const std::vector<uint16_t>& masks, std::vector<float>& amplitude) {
    HOLO_CHECK(masks.size() == amplitude.size());
    for (std::size_t i = 0; i < masks.size(); ++i) amplitude[i] *= VisibilityWeight(masks[i]);
}

}  // namespace holo
