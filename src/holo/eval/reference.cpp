#include "holo/eval/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "holo/project/pipeline.h"
#include "holo/project/project.h"
#include "holo/scatter/scatter.h"
#include "holo/shade/shade.h"

namespace holo {
namespace {

PinholeLayer MakeLayer(int width, int height) {
    PinholeLayer layer;
    for (RealPlane& p : layer.radiance.channel) p = RealPlane(width, height);
    layer.viewDepth = RealPlane(width, height);
    layer.hit.assign(std::size_t(width) * height, 0);
    return layer;
}

}  // namespace

PinholeReference RenderPinholeReference(const PointPipeline& pipeline, const RunOptions& options) {
    const Scene& scene = pipeline.GetScene();
    const Camera& camera = pipeline.GetCamera();
    const int width = options.slm.width, height = options.slm.height;
    const std::size_t pixels = std::size_t(width) * height;
    // Slots [l pixels, (l + 1) pixels): the l-th surface along each pixel's ray (0: front).
    const int layers = kPinholeLayers;
    ScenePoints points;
    points.resize(layers * pixels);
    for (int k = 0; k < 3; ++k) std::fill(points.albedo[k].begin(), points.albedo[k].end(), 0.0f);
    std::fill(points.normal[2].begin(), points.normal[2].end(), 1.0f);
    std::vector<uint8_t> hit(layers * pixels, 0);
    std::vector<float> hitT(pixels, 0.0f);  // the last hit along each pixel's ray
    auto pixelRay = [&](std::size_t p, Ray& ray) {
        int i = int(p % width), j = int(p / width);
        double x = (i + 0.5) * 2.0 / width - 1.0, y = 1.0 - (j + 0.5) * 2.0 / height;
        Vec3 d = ImagePlanePoint(camera, x, y) - camera.position;
        ray = Ray{float(camera.position.x),
                  float(camera.position.y),
                  float(camera.position.z),
                  float(d.x),
                  float(d.y),
                  float(d.z)};
    };
    const RayTracer& tracer = pipeline.Tracer();
    tracer.IntersectEach(pixels, pixelRay, [&](std::size_t p, const Ray& ray, const Hit& h) {
        if (!h.Valid()) return;
        hit[p] = 1;
        hitT[p] = h.t;
        StoreHit(scene, camera, ray, h, points, p);
    });
    // The next surfaces: the same ray, starting just past the previous hit.
    for (int l = 1; l < layers; ++l) {
        const std::size_t previous = std::size_t(l - 1) * pixels, slot = std::size_t(l) * pixels;
        tracer.IntersectEach(
            pixels,
            [&](std::size_t p, Ray& ray) {
                pixelRay(p, ray);
                if (hit[previous + p])
                    ray.tNear = hitT[p] * 1.0001f + 1e-5f;
                else
                    ray.tFar = 0.0f;  // nothing in front: nothing behind
            },
            [&](std::size_t p, const Ray& ray, const Hit& h) {
                if (!hit[previous + p] || !h.Valid()) return;
                hit[slot + p] = 1;
                hitT[p] = h.t;
                StoreHit(scene, camera, ray, h, points, slot + p);
            });
    }
    Shade(tracer, pipeline.GetLighting(), points);

    PinholeReference reference;
    reference.front = MakeLayer(width, height);
    reference.back = MakeLayer(width, height);
    reference.deeper.assign(std::size_t(layers - 2), MakeLayer(width, height));
    float maximum = 0.0f;
    for (std::size_t p = 0; p < pixels; ++p)
        if (hit[p])
            for (int k = 0; k < 3; ++k) maximum = std::max(maximum, points.radiance[k][p]);
    reference.radianceScale = maximum > 0.0f ? 1.0 / maximum : 1.0;
    for (int layer = 0; layer < layers; ++layer) {
        PinholeLayer& out = layer == 0   ? reference.front
                            : layer == 1 ? reference.back
                                         : reference.deeper[std::size_t(layer - 2)];
        for (std::size_t p = 0; p < pixels; ++p) {
            std::size_t q = layer * pixels + p;
            if (!hit[q]) continue;
            out.hit[p] = 1;
            out.viewDepth.data[p] = points.viewDepth[q];
            for (int k = 0; k < 3; ++k)
                out.radiance.channel[k].data[p] = float(points.radiance[k][q] * reference.radianceScale);
        }
    }
    return reference;
}

RealPlane RemappedDepth(const PinholeLayer& layer, const RunOptions& options) {
    RealPlane depth(layer.viewDepth.width, layer.viewDepth.height);
    for (std::size_t p = 0; p < depth.size(); ++p)
        if (layer.hit[p])
            depth.data[p] = float(RemapDepth(layer.viewDepth.data[p], options.scene.dNear, options.scene.dFar,
                                             options.hologram.dMin, options.hologram.dMax));
    return depth;
}

double RemappedDepthQuantile(const PinholeReference& reference, const RunOptions& options, double quantile) {
    RealPlane depth = RemappedDepth(reference.front, options);
    std::vector<float> values;
    for (std::size_t p = 0; p < depth.size(); ++p)
        if (reference.front.hit[p]) values.push_back(depth.data[p]);
    if (values.empty()) return 0.5 * (options.hologram.dMin + options.hologram.dMax);
    std::size_t k = std::min(values.size() - 1, std::size_t(quantile * double(values.size() - 1) + 0.5));
    std::nth_element(values.begin(), values.begin() + k, values.end());
    return values[k];
}

double MedianRemappedDepth(const PinholeReference& reference, const RunOptions& options) {
    return RemappedDepthQuantile(reference, options, 0.5);
}

OffAxisView OffAxisReference(const PinholeReference& reference, const RunOptions& options, double pupilX,
                             double focusDepth, int parallaxSign) {
    const int width = options.slm.width, height = options.slm.height;
    const std::size_t pixels = std::size_t(width) * height;
    const PinholeLayer* layers[2] = {&reference.front, &reference.back};
    RealPlane depths[2] = {RemappedDepth(reference.front, options), RemappedDepth(reference.back, options)};
    OffAxisView view;
    for (RealPlane& p : view.image.channel) p = RealPlane(width, height);
    view.valid.assign(pixels, 0);
    view.offAxisOnly.assign(pixels, 0);
    const float kFar = std::numeric_limits<float>::infinity();
    for (int c = 0; c < kChannels; ++c) {
        const double sinAlpha = pupilX * options.slm.wavelengths[c] / (2.0 * options.slm.pitch);
        // A point d' - d'_f behind the focus plane, seen along a ray tilted by alpha, lies
        // (d' - d'_f) tan(alpha) to the side on the focus plane.
        const double shiftPerDepth =
            parallaxSign * sinAlpha / std::sqrt(1.0 - sinAlpha * sinAlpha) / options.slm.pitch;
        // Row by row: each source pixel covers [i - 1/2, i + 1/2] shifted by its parallax; the
        // target pixels whose centres it covers take it when it is nearer (smaller d').
        RealPlane zbuffer(width, height, kFar);
        std::vector<uint8_t> frontCovered(pixels, 0);
        for (int l = 0; l < 2; ++l)
            for (int j = 0; j < height; ++j)
                for (int i = 0; i < width; ++i) {
                    std::size_t p = std::size_t(j) * width + i;
                    if (!layers[l]->hit[p]) continue;
                    const float d = depths[l].data[p];
                    const double shift = (d - focusDepth) * shiftPerDepth;
                    int first = int(std::ceil(i - 0.5 + shift)),
                        last = int(std::floor(i + 0.5 + shift - 1e-9));
                    for (int t = std::max(first, 0); t <= std::min(last, width - 1); ++t) {
                        std::size_t q = std::size_t(j) * width + t;
                        if (l == 0) frontCovered[q] = 1;
                        if (d < zbuffer.data[q]) {
                            zbuffer.data[q] = d;
                            view.image.channel[c].data[q] = layers[l]->radiance.channel[c].data[p];
                            if (c == 1) view.valid[q] = 1;
                        }
                    }
                }
        if (c == 1)
            for (std::size_t q = 0; q < pixels; ++q) view.offAxisOnly[q] = view.valid[q] && !frontCovered[q];
    }
    return view;
}

double LuminanceCorrelation(const RgbPlanes& a, const RgbPlanes& b) {
    const std::size_t n = a.channel[0].size();
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (std::size_t p = 0; p < n; ++p) {
        double x =
            0.2126 * a.channel[0].data[p] + 0.7152 * a.channel[1].data[p] + 0.0722 * a.channel[2].data[p];
        double y =
            0.2126 * b.channel[0].data[p] + 0.7152 * b.channel[1].data[p] + 0.0722 * b.channel[2].data[p];
        sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
    }
    double cov = sab - sa * sb / n, va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    return va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : 0.0;
}

}  // namespace holo
