// Image positions for the raycast scatterer (paper 3.1, DESIGN.md "Scattering"), in NDC
// [-1, 1]^2: uniform, stratified (jittered cells), or foveated around a gaze point.
//
// Foveation: eccentricity e is the distance to the gaze point on the image plane in units of
// the image's half-height, e = |((x - gx) W/H, y - gy)|, isotropic in visual angle. The
// density is proportional to
//     w(e) = 1                                  for e <= fovea_radius
//     w(e) = (1 + falloff (e - fovea_radius))^-2  beyond,
// the inverse square of a minimum angle of resolution growing linearly with eccentricity,
// the acuity model foveated renderers use (as in Hong et al.'s foveated holography).
// falloff = 0 is uniform.
//
// The per-sample maths is image_sampling_math.h's, which the GPU's primary rays run too;
// this class holds the parameters and the foveated radial CDF table they read.
#pragma once

#include <cstdint>
#include <vector>

#include "holo/core/options.h"
#include "holo/scatter/image_sampling_math.h"
#include "holo/util/random.h"

namespace holo {

struct ImageSample {
    float x, y;    // NDC
    float weight;  // 1 / (area x density): 1 for uniform and stratified
};

class ImageSampler {
  public:
    // aspect = W / H. Throws InputError for an unknown render.image_sampling.
    ImageSampler(const RenderOptions& render, double aspect);
    // Stratified sampling: the grid for `count` samples (sample i < cells takes cell i).
    void SetStrata(int64_t count);

    ImageSample Sample(const FrameRandom& random, uint64_t index) const;

    // The foveated density over NDC, normalised: it integrates to 1 over [-1, 1]^2.
    double FoveatedDensity(double x, double y) const { return FoveatedDensityAt(sampling_, x, y); }
    // Unnormalised acuity weight w(e).
    double AcuityWeight(double eccentricity) const { return AcuityWeightAt(sampling_, eccentricity); }
    double Eccentricity(double x, double y) const { return FoveaEccentricity(sampling_, x, y); }

    // What the GPU's primary rays need: the parameters, and for foveated sampling the radial
    // CDF at HOLO_FOVEA_TABLE + 1 evenly spaced e in [0, maxEccentricity] (else empty).
    const ImageSampling& Parameters() const { return sampling_; }
    const std::vector<double>& FoveaCdf() const { return cdfTable_; }

  private:
    double RadialCdf(double e) const;  // integral of s w(s) ds over [0, e]

    ImageSampling sampling_{};
    std::vector<double> cdfTable_;
};

}  // namespace holo
