#include "holo/eval/defocus_reference.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "holo/util/error.h"

namespace holo {
namespace {

struct Direction {
    double tx, ty;  // lateral displacement per unit of depth (tangents) along x (columns) and rows
};

// Directions spread evenly over the aperture: the intersection of the pupil (centre c, radius P
// in units of the band: direction sines c sin(theta), P sin(theta)) with the cone of the disks
// (tan <= r tan(theta), Eq. 5). A Vogel spiral over the smaller disk, kept where it lies in the
// other, repeated with more points until about `target` are kept.
std::vector<Direction> ApertureDirections(double sinTheta, double tanTheta, const Pupil* pupil,
                                          double radiusScale, int target) {
    const double coneTan = radiusScale * tanTheta;
    const double coneSin = coneTan / std::sqrt(1.0 + coneTan * coneTan);
    struct Disk {
        double x, y, radius;
        bool Holds(double u, double v) const {
            return (u - x) * (u - x) + (v - y) * (v - y) <= radius * radius * (1.0 + 1e-12);
        }
    };
    const Disk cone{0.0, 0.0, coneSin};
    std::optional<Disk> pupilDisk;
    if (pupil) pupilDisk = Disk{pupil->cx * sinTheta, pupil->cy * sinTheta, pupil->radius * sinTheta};
    Disk sampled = cone;
    std::optional<Disk> other;
    if (pupilDisk) {
        if (pupilDisk->radius < cone.radius)
            sampled = *pupilDisk, other = cone;
        else
            other = *pupilDisk;
    }
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    std::vector<std::pair<double, double>> kept;
    int count = target;
    for (int attempt = 0; attempt < 4; ++attempt) {
        kept.clear();
        for (int k = 0; k < count; ++k) {
            const double rho = sampled.radius * std::sqrt((k + 0.5) / count), phi = k * golden;
            const double u = sampled.x + rho * std::cos(phi), v = sampled.y + rho * std::sin(phi);
            if (!other || other->Holds(u, v)) kept.push_back({u, v});
        }
        if (int(kept.size()) >= target || int(kept.size()) == count) break;
        count = int(std::min<int64_t>(
            int64_t(count) * 64,
            int64_t(std::ceil(double(count) * target / std::max<std::size_t>(kept.size(), 1)))));
    }
    if (kept.empty()) {
        // The pupil misses the disks' cone: no light would reach the eye. Keep the pupil centre's
        // nearest direction inside the cone, so that the reference is the nearest view it has.
        double u = pupilDisk ? pupilDisk->x : 0.0, v = pupilDisk ? pupilDisk->y : 0.0;
        const double norm = std::hypot(u, v);
        if (norm > coneSin) u *= coneSin / norm, v *= coneSin / norm;
        kept.push_back({u, v});
    }
    std::vector<Direction> directions;
    directions.reserve(kept.size());
    for (auto [u, v] : kept) {
        const double cosine = std::sqrt(std::max(1e-12, 1.0 - u * u - v * v));
        directions.push_back({u / cosine, v / cosine});
    }
    return directions;
}

// One layer of the layered depth image, ready to move.
struct Layer {
    std::vector<float> offset;      // d' - d'_f, metres
    std::vector<float> z;           // depth order: d', or the largest float for an empty pixel
    std::vector<uint8_t> present;   // 1 where the layer has a surface (or, front only, the black sky)
    std::vector<uint32_t> sources;  // the pixels that are present
    const RgbPlanes* radiance = nullptr;
};

}  // namespace

DefocusImage RenderDefocusReference(const PinholeReference& reference, const RunOptions& options,
                                    const DefocusView& view) {
    const int width = options.slm.width, height = options.slm.height;
    const std::size_t pixels = std::size_t(width) * height;
    HOLO_CHECK(reference.front.hit.size() == pixels);
    if (view.maxSamples < 1)
        ThrowInput("defocus reference: maxSamples {} must be at least 1", view.maxSamples);
    if (!(view.radiusScale > 0.0))
        ThrowInput("defocus reference: radius scale {} must be positive", view.radiusScale);

    // The layers: the front one everywhere (a pixel whose ray met nothing is black sky at d_max,
    // behind everything: Eq. 4 clamps an infinite depth to d_max), the others where they hit.
    std::vector<const PinholeLayer*> inputs{&reference.front, &reference.back};
    for (const PinholeLayer& l : reference.deeper) inputs.push_back(&l);
    std::vector<Layer> layers(inputs.size());
    double maxOffset = 0.0;
    for (std::size_t l = 0; l < inputs.size(); ++l) {
        const PinholeLayer& in = *inputs[l];
        if (in.hit.size() != pixels) continue;
        const RealPlane depth = RemappedDepth(in, options);
        Layer& out = layers[l];
        out.offset.assign(pixels, 0.0f);
        out.z.assign(pixels, std::numeric_limits<float>::max());
        out.present.assign(pixels, 0);
        out.radiance = &in.radiance;  // zero where the ray missed: the sky is black
        for (std::size_t p = 0; p < pixels; ++p) {
            if (in.hit[p]) {
                out.offset[p] = float(depth.data[p] - view.focusDepth);
                out.z[p] = depth.data[p];
            } else if (l == 0) {
                out.offset[p] = float(options.hologram.dMax - view.focusDepth);
            } else {
                continue;
            }
            out.present[p] = 1;
            out.sources.push_back(uint32_t(p));
            maxOffset = std::max(maxOffset, double(std::abs(out.offset[p])));
        }
    }

    DefocusImage result;
    for (int c = 0; c < kChannels; ++c) {
        const double sinTheta = options.slm.SinThetaMax(c), tanTheta = options.slm.TanThetaMax(c);
        // The blur radius of the farthest point from the focus plane, in pixels, sets N: about one
        // direction per pixel of the largest blur disk, so that its footprint is filled (the Vogel
        // spiral spreads them evenly), up to maxSamples.
        const double pupilTan =
            view.pupil ? view.pupil->radius * sinTheta /
                             std::sqrt(std::max(1e-12, 1.0 - std::pow(view.pupil->radius * sinTheta, 2)))
                       : tanTheta;
        const double apertureTan = std::min(pupilTan, view.radiusScale * tanTheta);
        const double blur = maxOffset * apertureTan / options.slm.pitch;
        const int target = int(std::clamp(std::ceil(std::numbers::pi * blur * blur),
                                          std::min(16.0, double(view.maxSamples)), double(view.maxSamples)));
        const std::vector<Direction> directions = ApertureDirections(
            sinTheta, tanTheta, view.pupil, view.radiusScale, std::min(target, view.maxSamples));
        result.samples[c] = int(directions.size());
        result.maxBlurPixels[c] = blur;

        // Fixed chunks of directions, each with its own sums, added in order: the same image
        // whatever the number of threads.
        const int chunks = int(std::min<std::size_t>(4, directions.size()));
        std::vector<std::vector<double>> sums(static_cast<std::size_t>(chunks));
        std::vector<std::vector<uint32_t>> counts(static_cast<std::size_t>(chunks));
        tbb::parallel_for(0, chunks, [&](int chunk) {
            std::vector<double>& sum = sums[std::size_t(chunk)];
            std::vector<uint32_t>& count = counts[std::size_t(chunk)];
            sum.assign(pixels, 0.0);
            count.assign(pixels, 0);
            std::vector<float> zbuffer(pixels), value(pixels);
            for (std::size_t v = std::size_t(chunk); v < directions.size(); v += std::size_t(chunks)) {
                const double kx = directions[v].tx / options.slm.pitch,
                             ky = directions[v].ty / options.slm.pitch;
                // Neighbours whose parallax differs by less than half a pixel are one surface.
                const double joinOffset = 0.5 / std::max(1e-30, std::hypot(kx, ky));
                std::fill(zbuffer.begin(), zbuffer.end(), std::numeric_limits<float>::infinity());
                for (const Layer& layer : layers) {
                    if (layer.present.empty()) continue;
                    const float* radiance = layer.radiance->channel[c].data.data();
                    for (uint32_t p : layer.sources) {
                        const int i = int(p % uint32_t(width)), j = int(p / uint32_t(width));
                        const double o = layer.offset[p];
                        const double x = i + o * kx, y = j + o * ky;
                        auto joined = [&](std::size_t q) {
                            return layer.present[q] && std::abs(layer.offset[q] - o) < joinOffset;
                        };
                        double left = x - 0.5, right = x + 0.5, top = y - 0.5, bottom = y + 0.5;
                        if (i > 0 && joined(p - 1)) left = 0.5 * (x + (i - 1) + layer.offset[p - 1] * kx);
                        if (i + 1 < width && joined(p + 1))
                            right = 0.5 * (x + (i + 1) + layer.offset[p + 1] * kx);
                        if (j > 0 && joined(p - width))
                            top = 0.5 * (y + (j - 1) + layer.offset[p - width] * ky);
                        if (j + 1 < height && joined(p + width))
                            bottom = 0.5 * (y + (j + 1) + layer.offset[p + width] * ky);
                        // Target centres t with left <= t < right (and top <= t < bottom).
                        const int i0 = std::max(0, int(std::ceil(left))),
                                  i1 = std::min(width - 1, int(std::ceil(right)) - 1);
                        const int j0 = std::max(0, int(std::ceil(top))),
                                  j1 = std::min(height - 1, int(std::ceil(bottom)) - 1);
                        const float z = layer.z[p], r = radiance[p];
                        for (int tj = j0; tj <= j1; ++tj)
                            for (int ti = i0; ti <= i1; ++ti) {
                                const std::size_t t = std::size_t(tj) * width + ti;
                                if (z < zbuffer[t]) zbuffer[t] = z, value[t] = r;
                            }
                    }
                }
                for (std::size_t t = 0; t < pixels; ++t)
                    if (zbuffer[t] != std::numeric_limits<float>::infinity()) sum[t] += value[t], ++count[t];
            }
        });
        RealPlane& out = result.image.channel[c];
        out = RealPlane(width, height);
        for (std::size_t t = 0; t < pixels; ++t) {
            double s = 0.0;
            uint32_t n = 0;
            for (int chunk = 0; chunk < chunks; ++chunk)
                s += sums[std::size_t(chunk)][t], n += counts[std::size_t(chunk)][t];
            out.data[t] = n ? float(s / n) : reference.front.radiance.channel[c].data[t];
        }
    }
    return result;
}

}  // namespace holo
