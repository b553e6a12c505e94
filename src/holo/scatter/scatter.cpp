#include "holo/scatter/scatter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "holo/gpu/device_rays.h"
#include "holo/scatter/viewport_math.h"
#include "holo/scene/surface_math.h"
#include "holo/util/error.h"

namespace holo {
namespace {

// Keeps the points whose `keep` flag is set, in order, array by array.
void Compact(ScenePoints& points, const std::vector<uint8_t>& keep) {
    std::size_t n = points.size(), kept = 0;
    for (std::size_t i = 0; i < n; ++i) kept += keep[i];
    if (kept == n) return;
    auto compact = [&](PointArray<float>& values) {
        std::size_t j = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (keep[i]) values[j++] = values[i];
        values.resize(kept);
    };
    for (int k = 0; k < 3; ++k) {
        compact(points.position[k]), compact(points.normal[k]), compact(points.geometricNormal[k]);
        compact(points.albedo[k]);
        compact(points.radiance[k]);
    }
    compact(points.ndcX), compact(points.ndcY), compact(points.lensX), compact(points.lensY);
    compact(points.viewDepth), compact(points.weight);
}

// A view pixel that hit nothing: no surface, no light.
void StoreMiss(ScenePoints& out, std::size_t q) {
    for (int k = 0; k < 3; ++k)
        out.position[k][q] = out.normal[k][q] = out.geometricNormal[k][q] = out.albedo[k][q] = out.radiance[k][q] =
            0.0f;
}

// Stores a surface point seen along `view` (from the eye towards the point): position,
// shading normal turned to the side the eye sees, albedo, view depth.
void StoreSurface(const SurfaceSample& s, const Vec3& view, const Camera& camera, ScenePoints& points,
                  std::size_t i) {
    double facing[3] = {s.geometricNormal.x, s.geometricNormal.y, s.geometricNormal.z};
    double normal[3] = {s.shadingNormal.x, s.shadingNormal.y, s.shadingNormal.z};
    const double along[3] = {view.x, view.y, view.z};
    FacingNormals(along, facing, normal);
    for (int k = 0; k < 3; ++k) {
        points.position[k][i] = float(s.position[k]);
        points.normal[k][i] = float(normal[k]);
        points.geometricNormal[k][i] = float(facing[k]);
        points.albedo[k][i] = s.albedo[k];
        points.radiance[k][i] = 0.0f;
    }
    points.viewDepth[i] = float(Dot(s.position - camera.position, camera.forward));
}

// Slot i of `points` from a primary ray the device made and traced: its image position,
// weight and lens point, and, when it hit, the surface. Returns whether it hit.
bool StoreDeviceSample(const Scene& scene, const Camera& camera, const PrimarySample& sample,
                       ScenePoints& points, std::size_t i) {
    points.ndcX[i] = sample.ndcX, points.ndcY[i] = sample.ndcY, points.weight[i] = sample.weight;
    points.lensX[i] = sample.lensX, points.lensY[i] = sample.lensY;
    if (!sample.hit.Valid()) return false;
    const Ray ray{0.0f, 0.0f, 0.0f, sample.dx, sample.dy, sample.dz};
    StoreHit(scene, camera, ray, sample.hit, points, i);
    return true;
}

// The device's primary rays into `samples`, reused per calling thread across frames (a
// thread_local named in the parallel lambdas would be each worker's own); their device time
// to stats.gpuScatterMs, their count to stats.pointsReadBack.
std::vector<PrimarySample>& DevicePrimaryHits(DeviceRays& rays, const Camera& camera,
                                              const PrimaryRays& primary, std::size_t count,
                                              ScatterStats& stats) {
    static thread_local std::vector<PrimarySample> store;
    Stats device;
    rays.PrimaryHits(camera, primary, count, store, &device);
    stats.gpuScatterMs += device.milliseconds["gpu_scatter"];
    stats.pointsReadBack += count;  // the hits, to be made into points here
    return store;
}

// DeviceRays::PrimaryPoints, its device time to stats.gpuScatterMs and the points it read back
// to stats.pointsReadBack; whether the device made the points.
bool DevicePrimaryPoints(DeviceRays& rays, const Camera& camera, const PrimaryRays& primary, std::size_t count,
                         ScenePoints& points, bool hostPoints, ScatterStats& stats) {
    Stats device;
    if (!rays.PrimaryPoints(camera, primary, count, points, hostPoints, &device)) return false;
    stats.gpuScatterMs += device.milliseconds["gpu_scatter"];
    stats.pointsReadBack += uint64_t(device.counters["surface_points_read_back"]);
    return true;
}

}  // namespace

double ViewCdf(std::span<double> cdf) {
    // The blocks' sums on all cores, their starts in order, then each entry moved by its start.
    constexpr std::size_t kBlock = HOLO_VIEW_CDF_BLOCK;
    const std::size_t n = cdf.size(), blocks = (n + kBlock - 1) / kBlock;
    std::vector<double> start(blocks);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 256), [&](const auto& range) {
        for (std::size_t b = range.begin(); b != range.end(); ++b) {
            double sum = 0.0;
            for (std::size_t q = b * kBlock; q < std::min(n, (b + 1) * kBlock); ++q) {
                sum += cdf[q];
                cdf[q] = sum;
            }
            start[b] = sum;
        }
    });
    double total = 0.0;
    for (double& s : start) {
        const double sum = s;
        s = total;
        total += sum;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 256), [&](const auto& range) {
        for (std::size_t b = range.begin(); b != range.end(); ++b)
            for (std::size_t q = b * kBlock; q < std::min(n, (b + 1) * kBlock); ++q) cdf[q] = start[b] + cdf[q];
    });
    return total;
}

ViewportLens ViewportLensPosition(int view, int views, double lensRadius) {
    // Antipodal pairs on a sunflower: pair q's two views sit at opposite angles q times the
    // golden angle and (+ pi), at the radius that halves the area of the annulus the pair
    // stands for, so every view represents 1 / N of the circle of confusion and the views'
    // centroid is the projection centre (no parallax bias). An odd count puts one view at the
    // centre, standing for the innermost 1 / N.
    constexpr double kGoldenAngle = 2.39996322972865332;  // pi (3 - sqrt 5)
    const bool centre = views % 2 == 1;
    if (centre && view == 0) return {0.0, 0.0};
    const int k = centre ? view - 1 : view;
    const int pair = k / 2;
    const double areaMid = centre ? 2.0 + 2.0 * pair : 1.0 + 2.0 * pair;  // in units of 1 / N
    const double radius = lensRadius * std::sqrt(areaMid / views);
    const double angle = pair * kGoldenAngle + (k % 2 ? kPi : 0.0);
    return {radius * std::cos(angle), radius * std::sin(angle)};
}

double SurfaceSampleWeight(const Camera& camera, Vec3 position, Vec3 normal, double totalArea) {
    // Area-uniform samples have image-plane density (1 / A) d^2 cos(alpha) / cos(theta), d the
    // view depth, theta the angle between the surface normal and the view ray, alpha the ray's
    // angle to the optical axis: the solid angle dA cos(theta) / r^2 (r = d / cos(alpha)) covers
    // dA_image = dA cos(theta) / (d^2 cos(alpha)) of the image plane at unit distance. The
    // weight is the uniform image density 1 / A_image over it.
    const Vec3 ray = position - camera.position;
    const double distance = Length(ray);
    const double depth = Dot(ray, camera.forward);
    if (!(distance > 0.0) || !(depth > 0.0)) return 0.0;
    const double cosTheta = std::abs(Dot(normal, ray)) / (Length(normal) * distance);
    const double cosAlpha = depth / distance;
    const double imageArea = 4.0 * camera.TanHalfFovX() * camera.tanHalfFovY;
    return totalArea * cosTheta / (imageArea * depth * depth * cosAlpha);
}

void StoreHit(const Scene& scene, const Camera& camera, const Ray& ray, const Hit& hit, ScenePoints& points,
              std::size_t i) {
    StoreSurface(SurfaceAt(scene, hit.primId, hit.u, hit.v), {ray.dx, ray.dy, ray.dz}, camera, points, i);
}

Scatterer::Scatterer(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                     const Lighting& lighting, const RenderOptions& render, const SlmSpec& slm)
    : scene_(scene),
      tracer_(tracer),
      camera_(camera),
      lighting_(lighting),
      render_(render),
      imageSampler_(render, camera.aspect) {
    if (render.scatterMethod == ScatterMethod::Gbuffer || render.scatterMethod == ScatterMethod::Viewports) {
        viewWidth_ = std::max(1, int(std::lround(slm.width * render.gbufferScale)));
        viewHeight_ = std::max(1, int(std::lround(slm.height * render.gbufferScale)));
    }
    if (render.scatterMethod == ScatterMethod::Surface) {
        areaCdf_.resize(scene.TriangleCount());
        double total = 0.0;
        for (std::size_t t = 0; t < scene.TriangleCount(); ++t) {
            const uint32_t* tri = &scene.indices[3 * t];
            Vec3 v0 = scene.Vertex(tri[0]);
            total += 0.5 * Length(Cross(scene.Vertex(tri[1]) - v0, scene.Vertex(tri[2]) - v0));
            areaCdf_[t] = total;
        }
    }
}

ScenePoints Scatterer::Scatter(int frame, int64_t count, ScatterStats* stats) const {
    ScenePoints points;
    Scatter(frame, count, points, stats);
    return points;
}

void Scatterer::Scatter(int frame, int64_t count, ScenePoints& points, ScatterStats* stats,
                        bool hostPoints) const {
    HOLO_CHECK(count >= 0);
    ScatterStats local;
    FrameRandom random{render_.seed, uint64_t(frame)};
    points.shaded = false;
    points.deviceCopy = 0;
    switch (render_.scatterMethod) {
        case ScatterMethod::Raycast:
            Raycast(random, count, local, points, hostPoints);
            break;
        case ScatterMethod::Gbuffer:
            Gbuffer(random, count, local, points, hostPoints);
            break;
        case ScatterMethod::Viewports:
            Viewports(random, count, local, points, hostPoints);
            break;
        case ScatterMethod::Surface:
            Surface(count, local, points);
            break;
    }
    local.samples = uint64_t(count);
    if (stats) *stats = local;
}

void Scatterer::Raycast(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                        bool hostPoints) const {
    ImageSampler sampler = imageSampler_;
    sampler.SetStrata(count);
    const Camera& camera = camera_;
    stats.rays += uint64_t(count);
    if (deviceRays_) {
        // The same rays made and traced on the device (render.rays, docs/gpu.md "Rays"), and
        // there made into surface points too where it can.
        PrimaryRays primary;
        primary.sampling = sampler.Parameters();
        primary.foveaCdf = sampler.FoveaCdf();
        primary.frameKey = RandomFrameKey(random.seed, random.frame);
        if (DevicePrimaryPoints(*deviceRays_, camera, primary, std::size_t(count), points, hostPoints, stats))
            return;
        points.resize(std::size_t(count));
        std::vector<uint8_t> hit(std::size_t(count), 0);
        const std::vector<PrimarySample>& samples =
            DevicePrimaryHits(*deviceRays_, camera, primary, std::size_t(count), stats);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(count), RayTracer::kGrain),
                          [&](const auto& range) {
                              for (std::size_t i = range.begin(); i != range.end(); ++i)
                                  hit[i] = StoreDeviceSample(scene_, camera, samples[i], points, i);
                          });
        Compact(points, hit);
        return;
    }
    points.resize(std::size_t(count));
    std::vector<uint8_t> hit(std::size_t(count), 0);
    tracer_.IntersectEach(
        std::size_t(count),
        [&](std::size_t i, Ray& ray) {
            ImageSample image = sampler.Sample(random, i);
            uint64_t lensBits = random.Bits(i, RandomPurpose::Lens);
            Vec3 offset = LensOffset(camera, UnitFloatHigh(lensBits), UnitFloatLow(lensBits));
            Vec3 origin = camera.position + offset;
            Vec3 direction = ImagePlanePoint(camera, image.x, image.y) - origin;
            ray = Ray{float(origin.x),    float(origin.y),    float(origin.z),
                      float(direction.x), float(direction.y), float(direction.z)};
            points.ndcX[i] = image.x, points.ndcY[i] = image.y, points.weight[i] = image.weight;
            points.lensX[i] = float(Dot(offset, camera.right));
            points.lensY[i] = float(Dot(offset, camera.up));
        },
        [&](std::size_t i, const Ray& ray, const Hit& h) {
            if (!h.Valid()) return;
            hit[i] = 1;
            StoreHit(scene_, camera, ray, h, points, i);
        });
    Compact(points, hit);
}

void Scatterer::RenderViews(std::span<const double> lenses, ScenePoints& out, std::vector<uint8_t>& hit,
                            ScatterStats& stats, std::size_t offset) const {
    const Camera& camera = camera_;
    const std::size_t views = lenses.size() / 2;
    const std::size_t rays = std::size_t(viewWidth_) * std::size_t(viewHeight_) * views;
    stats.rays += rays;
    PrimaryRays primary;
    primary.pixelGrid = true;
    primary.width = viewWidth_, primary.height = viewHeight_;
    primary.lensX = lenses[0], primary.lensY = lenses[1];
    if (views > 1) primary.viewLenses = lenses;
    const std::vector<PrimarySample>& samples = DevicePrimaryHits(*deviceRays_, camera, primary, rays, stats);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays, RayTracer::kGrain), [&](const auto& range) {
        for (std::size_t p = range.begin(); p != range.end(); ++p) {
            const std::size_t q = offset + p;
            hit[q] = StoreDeviceSample(scene_, camera, samples[p], out, q);
            if (!hit[q]) StoreMiss(out, q);
        }
    });
}

void Scatterer::RenderView(double lensX, double lensY, ScenePoints& out, std::size_t offset,
                           std::vector<uint8_t>& hit, ScatterStats& stats) const {
    if (deviceRays_) {
        const double lens[2] = {lensX, lensY};
        RenderViews(lens, out, hit, stats, offset);
        return;
    }
    const Camera& camera = camera_;
    const int width = viewWidth_, height = viewHeight_;
    const std::size_t pixels = std::size_t(width) * height;
    stats.rays += pixels;
    Vec3 origin = camera.position + lensX * camera.right + lensY * camera.up;
    tracer_.IntersectEach(
        pixels,
        [&](std::size_t p, Ray& ray) {
            float x = 0.0f, y = 0.0f;
            PixelCentreNdc(int(p % width), int(p / width), width, height, x, y);
            Vec3 direction = ImagePlanePoint(camera, x, y) - origin;
            ray = Ray{float(origin.x),    float(origin.y),    float(origin.z),
                      float(direction.x), float(direction.y), float(direction.z)};
            std::size_t q = offset + p;
            out.ndcX[q] = x, out.ndcY[q] = y, out.weight[q] = 1.0f;
            out.lensX[q] = float(lensX), out.lensY[q] = float(lensY);
        },
        [&](std::size_t p, const Ray& ray, const Hit& h) {
            std::size_t q = offset + p;
            hit[q] = h.Valid() ? 1 : 0;
            if (h.Valid())
                StoreHit(scene_, camera, ray, h, out, q);
            else
                StoreMiss(out, q);
        });
}

void Scatterer::Gbuffer(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                        bool hostPoints) const {
    // Dense G-buffer first (its cost is the baseline's), then n_p pixels drawn uniformly.
    const std::size_t pixels = std::size_t(viewWidth_) * viewHeight_;
    if (deviceRays_ && count > 0) {
        // Both on the device where it makes the surface points itself (docs/gpu.md).
        PrimaryRays primary;
        primary.pixelGrid = true;
        primary.width = viewWidth_, primary.height = viewHeight_;
        primary.frameKey = RandomFrameKey(random.seed, random.frame);
        if (DevicePrimaryPoints(*deviceRays_, camera_, primary, std::size_t(count), points, hostPoints, stats)) {
            stats.rays += pixels;
            return;
        }
    }
    std::lock_guard<std::mutex> lock(viewMutex_);
    ScenePoints& view = views_;
    view.resize(pixels);
    std::vector<uint8_t>& hit = viewHits_;
    hit.resize(pixels);
    RenderView(0.0, 0.0, view, 0, hit, stats);
    std::vector<std::size_t> chosen;
    chosen.reserve(std::size_t(count));
    for (int64_t s = 0; s < count; ++s) {
        const std::size_t p = UniformIndexOf(random.Bits(uint64_t(s), RandomPurpose::GbufferPixel), pixels);
        if (hit[p]) chosen.push_back(p);
    }
    points.resize(chosen.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chosen.size(), 4096), [&](const auto& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) points.CopyPoint(i, view, chosen[i]);
    });
}

void Scatterer::Viewports(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                          bool hostPoints) const {
    const int grid = render_.viewportGrid;
    const std::size_t pixels = std::size_t(viewWidth_) * viewHeight_;
    const std::size_t total = pixels * std::size_t(grid) * grid;
    std::lock_guard<std::mutex> lock(viewMutex_);
    ScenePoints& views = views_;
    views.resize(total);
    std::vector<uint8_t>& hit = viewHits_;
    hit.resize(total);
    if (deviceRays_) {
        // Every view's rays in one launch on the device, view v's pixels after view v - 1's,
        // made into points there where the device can (then they need not go up to be shaded).
        std::vector<double> lenses;
        for (int view = 0; view < grid * grid; ++view) {
            const ViewportLens lens = ViewportLensPosition(view, grid * grid, camera_.lensRadius);
            lenses.push_back(lens.x);
            lenses.push_back(lens.y);
        }
        PrimaryRays primary;
        primary.pixelGrid = true;
        primary.width = viewWidth_, primary.height = viewHeight_;
        primary.viewLenses = lenses;
        if (DevicePrimaryPoints(*deviceRays_, camera_, primary, total, views, hostPoints, stats)) {
            stats.rays += total;
            // Without the host's points the views stay on the device (unless
            // HOLO_VULKAN_HOST_POINTS=1 asks for every point on the host), are shaded there and
            // drawn from there (DeviceRays::DrawViewPoints): nothing of them read back.
            if (views.empty() && total > 0) {
                // The views' rays, their shading and the draw in one submission.
                Stats draw;
                const bool drawn = deviceRays_->DrawViewPoints(views, &lighting_, RandomFrameKey(random.seed, random.frame),
                                                               std::size_t(count), points, &draw);
                HOLO_CHECK(drawn);  // the views are the device's, shaded in the draw
                stats.shadowRays += uint64_t(draw.counters["shadow_rays"]);
                stats.gpuShadeMs += draw.milliseconds["gpu_shade"];
                stats.gpuScatterMs += draw.milliseconds["gpu_scatter"];
                return;
            }
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 65536), [&](const auto& range) {
                for (std::size_t q = range.begin(); q != range.end(); ++q)
                    hit[q] = ViewHit(views.normal[0][q], views.normal[1][q], views.normal[2][q]);
            });
        } else {
            RenderViews(lenses, views, hit, stats);
        }
    } else {
        for (int view = 0; view < grid * grid; ++view) {
            const ViewportLens lens = ViewportLensPosition(view, grid * grid, camera_.lensRadius);
            RenderView(lens.x, lens.y, views, std::size_t(view) * pixels, hit, stats);
        }
    }
    // Dense shading of every view pixel (misses have zero albedo, hence zero radiance).
    if (deviceRays_) {
        Stats device;
        stats.shadowRays += deviceRays_->Shade(lighting_, views, &device).shadowRays;
        stats.gpuShadeMs += device.milliseconds["gpu_shade"];
        stats.shadePointsUploaded += uint64_t(device.counters["shade_points_uploaded"]);
    } else {
        stats.shadowRays += Shade(tracer_, lighting_, views).shadowRays;
    }
    // CDF over luminance (viewport_math.h's blocked order), then one binary search per sample.
    std::vector<double>& cdf = viewCdf_;
    cdf.resize(total);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 65536), [&](const auto& range) {
        for (std::size_t q = range.begin(); q != range.end(); ++q)
            cdf[q] = ViewLuminance(hit[q] != 0, views.radiance[0][q], views.radiance[1][q], views.radiance[2][q]);
    });
    const double sum = ViewCdf(cdf);
    if (!(sum > 0.0)) {
        points.resize(0);
        points.shaded = true;
        return;
    }
    points.resize(std::size_t(count));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(count), 4096), [&](const auto& range) {
        for (std::size_t s = range.begin(); s < range.end(); ++s) {
            double target = random.Uniform(s, RandomPurpose::ViewportSample) * sum;
            std::size_t q = std::min(
                total - 1, std::size_t(std::upper_bound(cdf.begin(), cdf.end(), target) - cdf.begin()));
            points.CopyPoint(s, views, q);
            const double luminance = cdf[q] - (q > 0 ? cdf[q - 1] : 0.0);
            points.weight[s] = ViewSampleWeight(sum, total, luminance);
        }
    });
    points.shaded = true;
}

void Scatterer::Surface(int64_t count, ScatterStats& stats, ScenePoints& points) const {
    // Static: the samples do not depend on the frame (frame 0's stream).
    FrameRandom random{render_.seed, 0};
    const Camera& camera = camera_;
    const double totalArea = areaCdf_.empty() ? 0.0 : areaCdf_.back();
    points.resize(std::size_t(count));
    std::vector<uint8_t> keep(std::size_t(count), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(count), 4096), [&](const auto& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            double target = random.Uniform(i, RandomPurpose::SurfaceTriangle) * totalArea;
            uint32_t t = uint32_t(std::min(
                areaCdf_.size() - 1,
                std::size_t(std::upper_bound(areaCdf_.begin(), areaCdf_.end(), target) - areaCdf_.begin())));
            uint64_t bits = random.Bits(i, RandomPurpose::SurfaceBarycentric);
            float root = std::sqrt(UnitFloatHigh(bits)), v = UnitFloatLow(bits);
            SurfaceSample s = SurfaceAt(scene_, t, root * (1.0f - v), root * v);
            ViewProjection view = Project(camera, s.position);
            if (!(view.depth > 1e-6)) continue;  // behind the camera: cannot be projected
            keep[i] = 1;
            StoreSurface(s, s.position - camera.position, camera, points, i);
            points.ndcX[i] = float(view.ndcX), points.ndcY[i] = float(view.ndcY);
            points.lensX[i] = points.lensY[i] = 0.0f;
            points.weight[i] = float(SurfaceSampleWeight(camera, s.position, s.geometricNormal, totalArea));
        }
    });
    Compact(points, keep);
}

}  // namespace holo
