// viewports:K's draw of its points from its views (Scatterer::Viewports, the baseline of paper
// 4.1) in the common subset of C++20 and GLSL 4.50 (with
// GL_EXT_shader_explicit_arithmetic_types_int64), so that the host and the device
// (gpu/shaders/viewdraw.comp) draw the same view pixels with the same weights: each pixel's
// luminance, the cumulative distribution over every view's pixels in blocks, and a sample's
// weight.
//
// The distribution is summed in a fixed order that a device can follow in parallel: within
// each block of HOLO_VIEW_CDF_BLOCK pixels in pixel order from 0, then the blocks' totals in
// block order, each pixel's entry its block's start plus its sum within the block (the first
// block's start is 0, so its entries are the sums themselves). A sample with uniform u in
// [0, 1) takes the first pixel whose entry exceeds u times the total (std::upper_bound; the
// last pixel where none does), with weight total / (N L) for N pixels and its luminance L.
#ifndef HOLO_SCATTER_VIEWPORT_MATH_H
#define HOLO_SCATTER_VIEWPORT_MATH_H

#ifdef __cplusplus
#include <algorithm>
#include <cstdint>
#define HOLO_VIEW_FN inline
#define HOLO_VIEW_MAX(a, b) std::max(a, b)
#define HOLO_VIEW_PRECISE
namespace holo {
// Rec. 709 luma weights.
inline constexpr double kViewLumaR = 0.2126, kViewLumaG = 0.7152, kViewLumaB = 0.0722;
#else
#define HOLO_VIEW_FN
#define HOLO_VIEW_MAX(a, b) max(a, b)
#define HOLO_VIEW_PRECISE precise
const double kViewLumaR = 0.2126LF, kViewLumaG = 0.7152LF, kViewLumaB = 0.0722LF;
#endif

#define HOLO_VIEW_CDF_BLOCK 256

// Whether a view pixel's ray hit the scene: a miss is stored as a point with no normal
// (StoreMiss), a hit's normal is a unit vector.
HOLO_VIEW_FN bool ViewHit(float nx, float ny, float nz) { return nx != 0.0f || ny != 0.0f || nz != 0.0f; }

// A view pixel's share of the draw: its luminance where its ray hit the scene, else 0; never
// negative. The products and sums in this order, each rounded (no fused multiply-add: precise
// in GLSL).
HOLO_VIEW_FN double ViewLuminance(bool hit, float r, float g, float b) {
    if (!hit) return 0.0;
    HOLO_VIEW_PRECISE const double luminance = kViewLumaR * double(r) + kViewLumaG * double(g) + kViewLumaB * double(b);
    return HOLO_VIEW_MAX(luminance, 0.0);
}

// The weight of a sample that took a pixel of luminance `luminance`: 1 / (n pdf) relative to
// uniform over all `pixels` view pixels, total / (N L).
HOLO_VIEW_FN float ViewSampleWeight(double total, uint64_t pixels, double luminance) {
    return float(total / (double(pixels) * luminance));
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_VIEW_FN
#undef HOLO_VIEW_MAX
#undef HOLO_VIEW_PRECISE

#endif  // HOLO_SCATTER_VIEWPORT_MATH_H
