#include "holo/shade/shade.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>

#include "holo/core/options.h"
#include "holo/shade/shade_math.h"

namespace holo {

Lighting MakeLighting(const Scene& scene, const SceneOptions& options, const Camera& camera) {
    Lighting lighting;
    lighting.lights = ResolveLights(scene, options, camera);
    for (int c = 0; c < 3; ++c) lighting.ambient[c] = float(options.ambient[c]);
    lighting.shadowBias = float(std::max(1e-5 * scene.ComputeBounds().Diagonal(), 1e-7));
    return lighting;
}

ShadeStats Shade(const RayTracer& tracer, const Lighting& lighting, ScenePoints& points) {
    constexpr int kPacket = RayTracer::kPacket;
    constexpr float kInvPi = HOLO_SHADE_INV_PI;
    static_assert(HOLO_SHADE_INV_PI == float(1.0 / kPi));
    const std::size_t n = points.size();
    std::atomic<uint64_t> shadowRays{0};
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, RayTracer::kGrain),
        [&](const tbb::blocked_range<std::size_t>& range) {
            uint64_t cast = 0;
            Ray rays[kPacket];
            uint8_t occluded[kPacket];
            float irradianceScale[kPacket];
            int slot[kPacket];
            for (std::size_t begin = range.begin(); begin < range.end(); begin += kPacket) {
                int count = int(std::min<std::size_t>(kPacket, range.end() - begin));
                float irradiance[3][kPacket];
                for (int c = 0; c < 3; ++c)
                    for (int k = 0; k < count; ++k) irradiance[c][k] = lighting.ambient[c];
                for (const Light& light : lighting.lights) {
                    // Rays only for points that face the light; the others get nothing from it.
                    int m = 0;
                    for (int k = 0; k < count; ++k) {
                        std::size_t i = begin + k;
                        const bool point = light.type == Light::Type::Point;
                        const Vec3 where = point ? light.position : light.direction;
                        Ray& ray = rays[m];
                        ray.tNear = 0.0f;
                        if (!ShadowRay(point ? HOLO_LIGHT_POINT : HOLO_LIGHT_DIRECTIONAL, float(where.x),
                                       float(where.y), float(where.z), points.position[0][i], points.position[1][i],
                                       points.position[2][i], points.normal[0][i], points.normal[1][i],
                                       points.normal[2][i], lighting.shadowBias, ray.ox, ray.oy, ray.oz, ray.dx,
                                       ray.dy, ray.dz, ray.tFar, irradianceScale[m]))
                            continue;
                        slot[m] = k;
                        ++m;
                    }
                    if (m == 0) continue;
                    tracer.OccludedPacket(rays, occluded, m);
                    cast += uint64_t(m);
                    for (int j = 0; j < m; ++j) {
                        if (occluded[j]) continue;
                        const float e = irradianceScale[j];
                        for (int c = 0; c < 3; ++c) irradiance[c][slot[j]] += light.intensity[c] * e;
                    }
                }
                for (int c = 0; c < 3; ++c)
                    for (int k = 0; k < count; ++k)
                        points.radiance[c][begin + k] =
                            points.albedo[c][begin + k] * irradiance[c][k] * kInvPi;
            }
            shadowRays.fetch_add(cast, std::memory_order_relaxed);
        });
    tracer.ThrowPendingError();
    points.shaded = true;
    return {shadowRays.load()};
}

}  // namespace holo
