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

namespace {

// The amplitude scale's inverse: the option's, or the field's peak amplitude's (NaN pixels
// passed over).
float InverseScale(const ComplexPlane& field, const DoublePhaseOptions& options) {
    HOLO_CHECK(options.amplitudeScale >= 0.0f && std::isfinite(options.amplitudeScale));
    if (options.amplitudeScale > 0.0f) return 1.0f / options.amplitudeScale;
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
    return DoublePhaseInverseScale(peak);
}

// Pixels [first, first + n) of row j coded into `out` (vectorised: the selects are bit masks).
void CodeRow(const ComplexPlane& field, int j, int first, int n, float inverseScale, float* out) {
    const Complex* row = &field.data[std::size_t(j) * std::size_t(field.width) + std::size_t(first)];
    for (int k = 0; k < n; ++k) {
        const float re = row[k].real(), im = row[k].imag();
        out[k] = DoublePhaseAt(FastArg(re, im), DoublePhaseNorm(re, im), inverseScale, ((first + k + j) & 1) != 0);
    }
}

}  // namespace

RealPlane DoublePhase(const ComplexPlane& field, const DoublePhaseOptions& options) {
    const float inverseScale = InverseScale(field, options);
    RealPlane phase(field.width, field.height);
    tbb::parallel_for(0, field.height, [&](int j) {
        CodeRow(field, j, 0, field.width, inverseScale, &phase.data[std::size_t(j) * std::size_t(field.width)]);
    });
    return phase;
}

// The phases and their LUT levels in one pass, a batch of a row at a time (no phase plane).
std::vector<uint8_t> EncodeDoublePhase(const ComplexPlane& field, const Lut& lut,
                                       const DoublePhaseOptions& options) {
    constexpr int kBatch = 512;
    const float inverseScale = InverseScale(field, options);
    std::vector<uint8_t> levels(field.size());
    const uint8_t* table = lut.Table();
    tbb::parallel_for(0, field.height, [&](int j) {
        alignas(64) float phase[kBatch];
        alignas(64) uint32_t bins[kBatch];
        uint8_t* out = &levels[std::size_t(j) * std::size_t(field.width)];
        for (int first = 0; first < field.width; first += kBatch) {
            const int n = std::min(kBatch, field.width - first);
            CodeRow(field, j, first, n, inverseScale, phase);
            for (int k = 0; k < n; ++k) bins[k] = WrappedPhaseBin(phase[k]);
            for (int k = 0; k < n; ++k) out[first + k] = table[bins[k]];
        }
    });
    return levels;
}

}  // namespace holo
