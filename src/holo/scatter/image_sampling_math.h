// The raycast scatterer's image positions (image_sampling.h: uniform, stratified, foveated)
// and the gbuffer's pixel centres in the common subset of C++20 and GLSL 4.50 (with
// GL_EXT_shader_explicit_arithmetic_types_int64), so that the CPU's ImageSampler and the GPU's
// primary rays (gpu/shaders/primary.rgen) draw the same samples from the same random streams
// (random_math.h). The foveated inverse CDF reads its table through HOLO_FOVEA_CDF(k): C++
// passes the table as an argument (HOLO_FOVEA_TABLE_PARAM, HOLO_FOVEA_TABLE_ARG); a shader
// defines HOLO_FOVEA_CDF as its buffer before including this file and passes nothing.
#ifndef HOLO_SCATTER_IMAGE_SAMPLING_MATH_H
#define HOLO_SCATTER_IMAGE_SAMPLING_MATH_H

#include "holo/scene/camera_math.h"
#include "holo/util/random_math.h"

#ifdef __cplusplus
#include <cmath>
#include <cstdint>
#define HOLO_SAMPLING_FN inline
#define HOLO_SAMPLING_OUT(type) type&
#define HOLO_SAMPLING_UINT uint32_t
#define HOLO_SAMPLING_SQRT(x) std::sqrt(x)
#define HOLO_SAMPLING_ABS(x) std::abs(x)
#define HOLO_FOVEA_TABLE_PARAM , const double* foveaCdf
#define HOLO_FOVEA_TABLE_ARG(table) , table
#define HOLO_FOVEA_CDF(k) foveaCdf[k]
namespace holo {
#else
#define HOLO_SAMPLING_FN
#define HOLO_SAMPLING_OUT(type) out type
#define HOLO_SAMPLING_UINT uint
#define HOLO_SAMPLING_SQRT(x) sqrt(x)
#define HOLO_SAMPLING_ABS(x) abs(x)
#define HOLO_FOVEA_TABLE_PARAM
#define HOLO_FOVEA_TABLE_ARG(table)
#endif

#define HOLO_SAMPLING_UNIFORM 0u
#define HOLO_SAMPLING_STRATIFIED 1u
#define HOLO_SAMPLING_FOVEATED 2u
// Intervals of the foveated radial CDF table (HOLO_FOVEA_TABLE + 1 values), and the
// rejection attempts before a sample falls back to the gaze point.
#define HOLO_FOVEA_TABLE 4096
#define HOLO_FOVEA_ATTEMPTS 256

// The sampling of one run (image_sampling.h's parameters), std430 for the GPU: doubles first.
struct ImageSampling {
    double gazeX, gazeY;  // the gaze point, NDC
    double aspect;        // W / H
    double foveaRadius, falloff;
    double normalisation;        // integral of the acuity weight over the image
    double maxEccentricity;      // the table's range of eccentricities
    int64_t stridesX, stridesY;  // the stratified grid
    HOLO_SAMPLING_UINT mode;     // HOLO_SAMPLING_UNIFORM, _STRATIFIED or _FOVEATED
    HOLO_SAMPLING_UINT padding;
};

// Eccentricity in units of the image's half-height: |((x - gx) W / H, y - gy)|.
HOLO_SAMPLING_FN double FoveaEccentricity(ImageSampling s, double x, double y) {
    const double dx = (x - s.gazeX) * s.aspect, dy = y - s.gazeY;
    return HOLO_SAMPLING_SQRT(dx * dx + dy * dy);
}

// The unnormalised acuity weight w(e) (image_sampling.h).
HOLO_SAMPLING_FN double AcuityWeightAt(ImageSampling s, double e) {
    if (e <= s.foveaRadius) return 1.0;
    const double m = 1.0 + s.falloff * (e - s.foveaRadius);
    return 1.0 / (m * m);
}

// The foveated density over NDC, normalised to integrate to 1 over [-1, 1]^2.
HOLO_SAMPLING_FN double FoveatedDensityAt(ImageSampling s, double x, double y) {
    return AcuityWeightAt(s, FoveaEccentricity(s, x, y)) / s.normalisation;
}

// The eccentricity whose radial CDF is u of the table's total: the first table entry not
// below the target (a lower bound), then linear between it and the one before.
HOLO_SAMPLING_FN double FoveaInverseCdf(ImageSampling s, float u HOLO_FOVEA_TABLE_PARAM) {
    // 2^-25 (exact in float) keeps u = 0 off the first entry.
    const double target = (double(u) + double(1.0f / 33554432.0f)) * HOLO_FOVEA_CDF(HOLO_FOVEA_TABLE);
    int low = 0, high = HOLO_FOVEA_TABLE + 1;
    while (low < high) {
        const int middle = (low + high) / 2;
        if (HOLO_FOVEA_CDF(middle) < target)
            low = middle + 1;
        else
            high = middle;
    }
    const int k = low < 1 ? 1 : (low > HOLO_FOVEA_TABLE ? HOLO_FOVEA_TABLE : low);
    const double f0 = HOLO_FOVEA_CDF(k - 1), f1 = HOLO_FOVEA_CDF(k);
    return s.maxEccentricity * (double(k - 1) + (f1 > f0 ? (target - f0) / (f1 - f0) : 0.0)) /
           double(HOLO_FOVEA_TABLE);
}

// Sample `index` of the frame whose key is `frameKey` (RandomFrameKey): NDC (x, y) and its
// weight 1 / (area x density), 1 for uniform and stratified.
//  uniform     (u, v) of the ImagePosition stream, scaled to [-1, 1]^2;
//  stratified  sample i < stridesX stridesY jitters cell i (row by row), the rest are uniform;
//  foveated    eccentricity by the inverse radial CDF, angle 2 pi v (cosine and sine in float,
//              as the lens's), kept when inside the image (rejection keeps the density exact
//              at the borders; attempt a > 0 draws index HOLO_FOVEA_ATTEMPTS i + a of the
//              ImageRejection stream), else the gaze point.
HOLO_SAMPLING_FN void ImageSampleAt(ImageSampling s, uint64_t frameKey, uint64_t index HOLO_FOVEA_TABLE_PARAM,
                                    HOLO_SAMPLING_OUT(float) x, HOLO_SAMPLING_OUT(float) y,
                                    HOLO_SAMPLING_OUT(float) weight) {
    uint64_t bits = RandomIndexBits(frameKey, index, uint64_t(HOLO_PURPOSE_IMAGE_POSITION));
    float u = UnitFloatHigh(bits), v = UnitFloatLow(bits);
    weight = 1.0f;
    x = 2.0f * u - 1.0f;
    y = 2.0f * v - 1.0f;
    if (s.mode == HOLO_SAMPLING_UNIFORM) return;
    if (s.mode == HOLO_SAMPLING_STRATIFIED) {
        const int64_t cell = int64_t(index);
        if (cell >= s.stridesX * s.stridesY) return;
        const int64_t cx = cell % s.stridesX, cy = cell / s.stridesX;
        // The cell's integer plus the jitter in float, as the CPU always added them.
        x = float(2.0 * double(float(cx) + u) / double(s.stridesX) - 1.0);
        y = float(2.0 * double(float(cy) + v) / double(s.stridesY) - 1.0);
        return;
    }
    for (int attempt = 0; attempt < HOLO_FOVEA_ATTEMPTS; ++attempt) {
        if (attempt > 0) {
            bits = RandomIndexBits(frameKey, index * uint64_t(HOLO_FOVEA_ATTEMPTS) + uint64_t(attempt),
                                   uint64_t(HOLO_PURPOSE_IMAGE_REJECTION));
            u = UnitFloatHigh(bits);
            v = UnitFloatLow(bits);
        }
        double alongX = 0.0, alongY = 0.0;
        LensOffsetAlong(FoveaInverseCdf(s, u HOLO_FOVEA_TABLE_ARG(foveaCdf)), 1.0, double(v), alongX, alongY);
        const double px = s.gazeX + alongX / s.aspect, py = s.gazeY + alongY;
        if (HOLO_SAMPLING_ABS(px) <= 1.0 && HOLO_SAMPLING_ABS(py) <= 1.0) {
            x = float(px);
            y = float(py);
            weight = float(1.0 / (4.0 * FoveatedDensityAt(s, px, py)));
            return;
        }
    }
    x = float(s.gazeX);
    y = float(s.gazeY);
    weight = float(1.0 / (4.0 * FoveatedDensityAt(s, s.gazeX, s.gazeY)));
}

// The NDC of pixel (i, j)'s centre on a width x height grid, row 0 at the top (gbuffer and
// viewports:K views).
HOLO_SAMPLING_FN void PixelCentreNdc(int i, int j, int width, int height, HOLO_SAMPLING_OUT(float) x,
                                     HOLO_SAMPLING_OUT(float) y) {
    x = float((double(i) + 0.5) * 2.0 / double(width) - 1.0);
    y = float(1.0 - (double(j) + 0.5) * 2.0 / double(height));
}

#ifdef __cplusplus
}  // namespace holo
#undef HOLO_FOVEA_CDF
#endif
#undef HOLO_SAMPLING_FN
#undef HOLO_SAMPLING_OUT
#undef HOLO_SAMPLING_SQRT
#undef HOLO_SAMPLING_ABS
#undef HOLO_FOVEA_TABLE_PARAM
#undef HOLO_FOVEA_TABLE_ARG
#undef HOLO_SAMPLING_UINT

#endif  // HOLO_SCATTER_IMAGE_SAMPLING_MATH_H
