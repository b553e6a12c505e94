#include "holo/scatter/image_sampling.h"

#include <algorithm>
#include <cmath>

#include "holo/util/error.h"

namespace holo {

ImageSampler::ImageSampler(const RenderOptions& render, double aspect) {
    sampling_.aspect = aspect;
    sampling_.gazeX = render.gaze[0];
    sampling_.gazeY = render.gaze[1];
    sampling_.foveaRadius = render.foveaRadius;
    sampling_.falloff = render.foveaFalloff;
    sampling_.normalisation = 4.0;
    sampling_.stridesX = sampling_.stridesY = 1;
    if (render.imageSampling == "stratified")
        sampling_.mode = HOLO_SAMPLING_STRATIFIED;
    else if (render.imageSampling == "foveated")
        sampling_.mode = HOLO_SAMPLING_FOVEATED;
    else if (render.imageSampling == "uniform")
        sampling_.mode = HOLO_SAMPLING_UNIFORM;
    else
        ThrowInput("render.image_sampling = \"{}\" is unknown (uniform, stratified, foveated)",
                   render.imageSampling);
    if (sampling_.mode == HOLO_SAMPLING_FOVEATED) {
        double maxEccentricity = 0.0;
        for (double cx : {-1.0, 1.0})
            for (double cy : {-1.0, 1.0}) maxEccentricity = std::max(maxEccentricity, Eccentricity(cx, cy));
        sampling_.maxEccentricity = maxEccentricity;
        constexpr int kTable = HOLO_FOVEA_TABLE;
        cdfTable_.resize(kTable + 1);
        for (int k = 0; k <= kTable; ++k) cdfTable_[k] = RadialCdf(maxEccentricity * k / kTable);
        // Normalisation over the image by the midpoint rule on a 512 x 512 grid (relative
        // error below 1e-4 for the default density).
        constexpr int kGrid = 512;
        double sum = 0.0;
        for (int j = 0; j < kGrid; ++j)
            for (int i = 0; i < kGrid; ++i)
                sum += AcuityWeight(
                    Eccentricity(-1.0 + (i + 0.5) * 2.0 / kGrid, -1.0 + (j + 0.5) * 2.0 / kGrid));
        sampling_.normalisation = sum * 4.0 / (double(kGrid) * kGrid);
    }
}

void ImageSampler::SetStrata(int64_t count) {
    // Cells about square on the image: stridesX / stridesY ~ W / H.
    int64_t n = std::max<int64_t>(count, 1);
    sampling_.stridesY = std::max<int64_t>(1, int64_t(std::floor(std::sqrt(double(n) / sampling_.aspect))));
    sampling_.stridesX = std::max<int64_t>(1, n / sampling_.stridesY);
}

double ImageSampler::RadialCdf(double e) const {
    double r = sampling_.foveaRadius, f = sampling_.falloff;
    if (e <= r || f == 0.0) return 0.5 * e * e;
    double u = 1.0 + f * (e - r);
    return 0.5 * r * r + ((r - 1.0 / f) * (1.0 - 1.0 / u) + std::log(u) / f) / f;
}

ImageSample ImageSampler::Sample(const FrameRandom& random, uint64_t index) const {
    ImageSample sample{};
    ImageSampleAt(sampling_, RandomFrameKey(random.seed, random.frame), index, cdfTable_.data(), sample.x,
                  sample.y, sample.weight);
    return sample;
}

}  // namespace holo
