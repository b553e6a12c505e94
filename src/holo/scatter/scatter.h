// Scatterers (paper 3.1, DESIGN.md "Scattering"): where the points of a frame lie, selected
// by render.scatter.
//  raycast      n_p rays, each from a point drawn uniformly on the circle of confusion
//               (radius r_c in the camera plane, image plane at unit distance) through an
//               image position (uniform, stratified or foveated); the first hit is a point.
//  gbuffer      one pinhole view rendered densely at gbuffer_scale x the SLM's resolution,
//               sub-sampled: n_p pixels drawn uniformly (the paper's naive baseline).
//  viewports:K  K x K pinhole views whose projection centres sit inside the circle of
//               confusion, each standing for an equal part of its area (antipodal pairs on a
//               sunflower, centroid at the centre: a square K x K grid would put its corner
//               views outside the aperture for K >= 4), each looking through the same image window; all pixels shaded; n_p
//               samples drawn from the CDF over luminance by binary search (Fricke et al. 2024).
//  surface      static samples on the triangles in proportion to area, visibility ignored
//               (Fricke et al. 2024's mesh-based method); the same points every frame,
//               weighted to the image-space density of uniform image samples
//               (SurfaceSampleWeight), so far and grazing surfaces are not brighter.
// Rays that miss the scene give no point, so a frame can hold fewer than n_p points.
#pragma once

#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "holo/core/options.h"
#include "holo/scatter/image_sampling.h"
#include "holo/scatter/scene_points.h"
#include "holo/scene/ray_tracer.h"
#include "holo/scene/scene.h"
#include "holo/shade/shade.h"

namespace holo {

// Stores the surface point a ray hit into slot i of `points`: position, shading normal turned
// to the side the ray comes from, albedo, view depth along the camera's axis; radiance 0 (the
// shading stage fills it). Shared by every scatterer and the evaluation's pinhole reference.
void StoreHit(const Scene& scene, const Camera& camera, const Ray& ray, const Hit& hit, ScenePoints& points,
              std::size_t i);

// Projection centre of view `view` of `views` for viewports:K (offsets along the camera's
// right and up, scene units, image plane at unit distance): inside the circle of confusion of
// radius `lensRadius`, equal areas per view, in antipodal pairs (an odd count adds the centre).
struct ViewportLens {
    double x, y;
};
ViewportLens ViewportLensPosition(int view, int views, double lensRadius);

// viewports:K's cumulative distribution over its views' pixels, in place: `cdf` holds each
// pixel's luminance (ViewLuminance) on entry and its entry of the distribution on return, in
// viewport_math.h's blocked order (the device's too); returns the total.
double ViewCdf(std::span<double> cdf);

// The Monte Carlo weight of an area-uniform surface sample at `position` with face normal
// `normal` on a scene of total area `totalArea`: uniform image density over its image density,
// A cos(theta) / (A_image d^2 cos(alpha)). 0 behind the camera.
double SurfaceSampleWeight(const Camera& camera, Vec3 position, Vec3 normal, double totalArea);

struct ScatterStats {
    uint64_t rays = 0;        // primary rays cast
    uint64_t shadowRays = 0;  // shading rays cast inside the scatterer (viewports)
    uint64_t samples = 0;     // samples drawn
    // The device's times (render.rays on the GPU, GPU timestamps), else 0: the primary rays,
    // and viewports:K's dense shading.
    double gpuScatterMs = 0, gpuShadeMs = 0;
    // Points whose surfaces the device made and the host read back into its ScenePoints
    // (render.rays on the GPU), or whose primary hits it read back to make them.
    uint64_t pointsReadBack = 0;
    // Points uploaded for the device's shading inside the scatterer (viewports:K's views where
    // the device did not make them).
    uint64_t shadePointsUploaded = 0;
};

class DeviceRays;

class Scatterer {
  public:
    // Everything referenced must outlive the Scatterer. `lighting` is used by viewports:K,
    // which shades its views densely.
    Scatterer(const Scene& scene, const RayTracer& tracer, const Camera& camera, const Lighting& lighting,
              const RenderOptions& render, const SlmSpec& slm);

    // The points of `frame` for n_p = `count` samples; random choices from
    // (render.seed, frame, sample index). Points of viewports:K come shaded.
    ScenePoints Scatter(int frame, int64_t count, ScatterStats* stats = nullptr) const;
    // The same into `out`, reusing its buffers: from the second frame on nothing is
    // allocated, which matters (fresh pages cost more than the rays on a VM).
    // hostPoints false: where the device makes the points itself (DeviceRays::PrimaryPoints)
    // it may keep them there only, `out` then empty but for out.deviceCopy and the device
    // knowing their count; a caller that reads nothing of them but through the device passes it.
    void Scatter(int frame, int64_t count, ScenePoints& out, ScatterStats* stats = nullptr,
                 bool hostPoints = true) const;

    // render.rays on the GPU: the primary rays of raycast, gbuffer and viewports:K are made
    // and traced by `rays` (the host stores the surfaces they hit), and viewports:K shades its
    // views there. nullptr: Embree.
    void UseDeviceRays(DeviceRays* rays) { deviceRays_ = rays; }

    ScatterMethod Method() const { return render_.scatterMethod; }
    // Resolution of the gbuffer / viewport views.
    int ViewWidth() const { return viewWidth_; }
    int ViewHeight() const { return viewHeight_; }

  private:
    void Raycast(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                 bool hostPoints) const;
    void Gbuffer(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                 bool hostPoints) const;
    void Viewports(const FrameRandom& random, int64_t count, ScatterStats& stats, ScenePoints& points,
                   bool hostPoints) const;
    void Surface(int64_t count, ScatterStats& stats, ScenePoints& points) const;
    // The device's primary rays of one view or several (lens offsets in pairs; views after
    // one another from `offset` in `out`), one launch.
    void RenderViews(std::span<const double> lenses, ScenePoints& out, std::vector<uint8_t>& hit,
                     ScatterStats& stats, std::size_t offset = 0) const;
    // All pixels of one view through pixel centres from the lens offset (lx, ly); misses
    // are marked in `hit`.
    void RenderView(double lensX, double lensY, ScenePoints& out, std::size_t offset,
                    std::vector<uint8_t>& hit, ScatterStats& stats) const;

    const Scene& scene_;
    const RayTracer& tracer_;
    const Camera& camera_;
    const Lighting& lighting_;
    RenderOptions render_;
    int viewWidth_ = 1, viewHeight_ = 1;
    ImageSampler imageSampler_;
    // The dense views of gbuffer and viewports:K, kept between frames (as a renderer keeps
    // its G-buffers) so that their cost is the rays and shading, not fresh memory.
    mutable std::mutex viewMutex_;
    mutable ScenePoints views_;
    mutable std::vector<uint8_t> viewHits_;
    mutable std::vector<double> viewCdf_;
    std::vector<double> areaCdf_;  // surface: prefix sums of triangle areas
    DeviceRays* deviceRays_ = nullptr;
};

}  // namespace holo
