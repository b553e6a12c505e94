#include "holo/splat/occlusion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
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
    const float sx = points.normal[0][p], sy = points.normal[1][p], sz = points.normal[2][p];
    if (!geometric) {
        nx = sx, ny = sy, nz = sz;
        return;
    }
    CullingNormal(sx, sy, sz, points.geometricNormal[0][p], points.geometricNormal[1][p],
                  points.geometricNormal[2][p], nx, ny, nz);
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
    const uint64_t visible = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, masks.size(), 65536), uint64_t(0),
        [&](const tbb::blocked_range<std::size_t>& range, uint64_t sum) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) sum += uint64_t(std::popcount(masks[i]));
            return sum;
        },
        [](uint64_t a, uint64_t b) { return a + b; });
    stats.segmentsCulled = stats.rays - visible;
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
    // Batches of whole points (RayTracer::kBatch rays: 8 points of 16 segments); each point's 16
    // aperture locations in SIMD lanes (SegmentApertureTargets), then its rays.
    constexpr std::size_t kPointsPerBatch = std::size_t(RayTracer::kBatch) / kDiskSegments;
    static_assert(kPointsPerBatch * kDiskSegments == std::size_t(RayTracer::kBatch));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const tbb::blocked_range<std::size_t>& range) {
        Ray rays[RayTracer::kBatch];
        for (std::size_t first = range.begin(); first < range.end(); first += kPointsPerBatch) {
            const std::size_t count = std::min(kPointsPerBatch, range.end() - first);
            for (std::size_t q = 0; q < count; ++q) {
                const std::size_t p = first + q;
                float u[kDiskSegments], v[kDiskSegments], tx[kDiskSegments], ty[kDiskSegments], tz[kDiskSegments];
                for (int segment = 0; segment < kDiskSegments; ++segment) {
                    const uint64_t bits = random.Bits(p * kDiskSegments + std::size_t(segment), RandomPurpose::Occlusion);
                    u[segment] = UnitFloatHigh(bits), v[segment] = UnitFloatLow(bits);
                }
                const int channel = channels ? std::min<int>(channels[p], kChannels - 1) : 0;
                SegmentApertureTargets(camera, cone[channel], u, v, tx, ty, tz);
                float nx, ny, nz;
                OcclusionNormal(points, p, geometric, nx, ny, nz);
                const float px = points.position[0][p], py = points.position[1][p], pz = points.position[2][p];
                for (int segment = 0; segment < kDiskSegments; ++segment) {
                    const std::size_t i = p * kDiskSegments + std::size_t(segment);
                    Ray& ray = rays[q * kDiskSegments + std::size_t(segment)];
                    if (!FacesAperture(tx[segment] - px, ty[segment] - py, tz[segment] - pz, nx, ny, nz)) {
                        selfOccluded[i] = 1;
                        ray = Ray{px, py, pz, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
                        continue;
                    }
                    // Direction to the aperture from the biased origin, stopping just short of it.
                    ray.tNear = 0.0f;
                    ray.tFar = HOLO_OCCLUSION_T_FAR;
                    OcclusionRay(px, py, pz, nx, ny, nz, settings.bias, tx[segment], ty[segment], tz[segment], ray.ox,
                                 ray.oy, ray.oz, ray.dx, ray.dy, ray.dz);
                }
            }
            tracer.OccludedPacket(rays, occluded.data() + first * kDiskSegments, int(count * kDiskSegments));
        }
    });
    tracer.ThrowPendingError();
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

void ApplyVisibilityWeights(const std::vector<uint16_t>& masks, std::span<float> amplitude) {
    HOLO_CHECK(masks.size() == amplitude.size());
    // The weight depends on the number of visible segments only: its 17 values once, so that
    // the double division and square root are not paid per point.
    std::array<float, kDiskSegments + 1> weightOf{};
    for (int visible = 0; visible <= kDiskSegments; ++visible)
        weightOf[std::size_t(visible)] = VisibilityWeight(uint16_t((1u << visible) - 1u));
    for (std::size_t i = 0; i < masks.size(); ++i) amplitude[i] *= weightOf[std::size_t(std::popcount(masks[i]))];
}

}  // namespace holo
