// Reference images for the evaluation (paper section 4 compares captures with the rendered
// scene): the pinhole render of the scene at the SLM's resolution, with the same shading as
// the points (one primary ray per pixel centre from the projection centre, shade/), linear RGB.
// Reconstructions focus on one plane; this is the all-in-focus image they are compared with,
// after the least-squares intensity scale (DESIGN.md "Reconstruction and metrics").
//
// A second layer holds, per pixel, the next surface along the same ray (what the first hides):
// with both, the view through an off-axis pupil is predicted by shifting each layer by its
// parallax (OffAxisReference), which marks the pixels that only an off-axis eye sees.
#pragma once

#include <cstdint>
#include <vector>

#include "holo/core/options.h"
#include "holo/reconstruct/reconstruct.h"

namespace holo {

class PointPipeline;

struct PinholeLayer {
    RgbPlanes radiance;        // linear, scaled with the reference (front layer's maximum = 1)
    RealPlane viewDepth;       // (p - camera position) . forward; 0 where the ray missed
    std::vector<uint8_t> hit;  // 1 where the ray hit a surface
};

struct PinholeReference {
    PinholeLayer front;          // the image
    PinholeLayer back;           // the next surface behind the front one
    // The surfaces behind `back` along the same ray (third hit and on): behind a closed object
    // such as a bunny, `back` is its far side and the wall comes only here (behind an ear in
    // front of the head, fifth). The defocus-aware reference (defocus_reference.h) needs the
    // wall that a blurred silhouette uncovers.
    std::vector<PinholeLayer> deeper;
    double radianceScale = 1.0;  // radiance = scene radiance x radianceScale
};

// Layers RenderPinholeReference peels: front, back and kPinholeLayers - 2 deeper ones.
constexpr int kPinholeLayers = 8;

// Renders the reference of `pipeline`'s scene at options.slm's resolution. Pixel (i, j) looks
// through NDC ((i + 0.5) 2 / W - 1, 1 - (j + 0.5) 2 / H), where the point projection puts a
// point of that pixel (DESIGN.md lateral placement).
PinholeReference RenderPinholeReference(const PointPipeline& pipeline, const RunOptions& options);

// d' of Eq. 4 for each pixel of a layer (0 where it missed).
RealPlane RemappedDepth(const PinholeLayer& layer, const RunOptions& options);

// The median d' over the pixels that hit a surface (the focus that covers most of the image).
double MedianRemappedDepth(const PinholeReference& reference, const RunOptions& options);
// The given quantile (0..1) of d' over the pixels that hit.
double RemappedDepthQuantile(const PinholeReference& reference, const RunOptions& options, double quantile);

// What an eye sees through a pupil centred at `pupilX` (fraction of the band along x) focused
// at remapped depth focusDepth: each layer's pixels shifted by (d' - d'_f) tan(alpha) / p, with
// sin(alpha) = pupilX lambda / (2p) per channel, the nearest surface winning. `valid` marks
// pixels some surface reaches; `offAxisOnly` those that the front layer leaves empty for the
// green channel and the back layer fills: surfaces hidden from the projection centre.
struct OffAxisView {
    RgbPlanes image;
    std::vector<uint8_t> valid;
    std::vector<uint8_t> offAxisOnly;
};
// parallaxSign = +1 is geometric optics (light through a pupil at +x goes towards +x, so a
// point in front of the focus plane moves towards -x); -1 the opposite.
OffAxisView OffAxisReference(const PinholeReference& reference, const RunOptions& options, double pupilX,
                             double focusDepth, int parallaxSign = 1);

// Pearson correlation of the luminances of two images (for matching a reference to a view).
double LuminanceCorrelation(const RgbPlanes& a, const RgbPlanes& b);

}  // namespace holo
