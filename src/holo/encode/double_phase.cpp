#include "holo/encode/double_phase.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

#include "holo/encode/double_phase_math.h"
#include "holo/encode/phase.h"
#include "holo/util/error.h"

namespace holo {

RealPlane DoublePhase(const ComplexPlane& field, const DoublePhaseOptions& options) {
    HOLO_CHECK(options.amplitudeScale >= 0.0f && std::isfinite(options.amplitudeScale));
    float inverseScale = options.amplitudeScale > 0.0f ? 1.0f / options.amplitudeScale : 0.0f;
    if (options.amplitudeScale == 0.0f) {
        // The largest squared amplitude; NaN pixels are passed over.
        const float peak = tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, field.size(), 1 << 16), 0.0f,
            [&](const auto& range, float best) {
                for (std::size_t k = range.begin(); k < range.end(); ++k) {
                    const float norm = DoublePhaseNorm(field.data[k].real(), field.data[k].imag());
                    best = norm > best ? norm : best;
                }
                return best;
            },
            [](float a, float b) { return std::max(a, b); });
        inverseScale = DoublePhaseInverseScale(peak);
    }
    RealPlane phase(field.width, field.height);
    tbb::parallel_for(0, field.height, [&](int j) {
        const Complex* row = &field.data[std::size_t(j) * std::size_t(field.width)];
        float* out = &phase.data[std::size_t(j) * std::size_t(field.width)];
        for (int i = 0; i < field.width; ++i) {
            const float re = row[i].real(), im = row[i].imag();
            out[i] = DoublePhaseAt(FastArg(re, im), DoublePhaseNorm(re, im), inverseScale, ((i + j) & 1) != 0);
        }
    });
    return phase;
}

std::vector<uint8_t> EncodeDoublePhase(const ComplexPlane& field, const Lut& lut,
                                       const DoublePhaseOptions& options) {
    return EncodeWrappedPhase(DoublePhase(field, options), lut);
}

}  // namespace holo
