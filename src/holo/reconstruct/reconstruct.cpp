#include "holo/reconstruct/reconstruct.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "holo/util/error.h"

namespace holo {
namespace {

// Writes the SLM field exp(j phi) into its window of the padded grid, zeros around it.
void FillSlmField(const RealPlane& phase, ComplexPlane& grid, int x0, int y0) {
    tbb::parallel_for(tbb::blocked_range<int>(0, grid.height, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) {
            Complex* row = &grid.data[std::size_t(j) * grid.width];
            int slmRow = j - y0;
            if (slmRow < 0 || slmRow >= phase.height) {
                std::fill(row, row + grid.width, Complex(0.0f));
                continue;
            }
            std::fill(row, row + x0, Complex(0.0f));
            const float* phi = &phase.data[std::size_t(slmRow) * phase.width];
            for (int i = 0; i < phase.width; ++i) row[x0 + i] = Complex(std::cos(phi[i]), std::sin(phi[i]));
            std::fill(row + x0 + phase.width, row + grid.width, Complex(0.0f));
        }
    });
}

// accumulated += weight |U|^2 over the window at (x0, y0).
void AccumulateIntensity(const ComplexPlane& field, int x0, int y0, float weight, RealPlane& accumulated) {
    tbb::parallel_for(tbb::blocked_range<int>(0, accumulated.height, 16),
                      [&](const tbb::blocked_range<int>& rows) {
                          for (int j = rows.begin(); j != rows.end(); ++j) {
                              const Complex* u = &field.data[std::size_t(j + y0) * field.width + x0];
                              float* out = &accumulated.data[std::size_t(j) * accumulated.width];
                              for (int i = 0; i < accumulated.width; ++i) out[i] += weight * std::norm(u[i]);
                          }
                      });
}

void CheckFocus(std::span<const double> focus) {
    if (focus.empty()) ThrowInput("reconstruct: no focus distance given");
    for (double z : focus)
        if (!std::isfinite(z)) ThrowInput("reconstruct: focus distance {} must be finite (metres)", z);
}

}  // namespace

std::vector<RealPlane> ReconstructChannel(std::span<const RealPlane> frames, double wavelength, double pitch,
                                          std::span<const double> focus, Padding padding, const Pupil* pupil,
                                          AsmPropagator& propagator, std::span<const double> power) {
    CheckFocus(focus);
    if (frames.empty()) return std::vector<RealPlane>(focus.size());
    if (!power.empty() && power.size() != frames.size())
        ThrowInput("reconstruct: {} channel powers for {} frames", power.size(), frames.size());
    for (double p : power)
        if (!(p >= 0.0) || !std::isfinite(p)) ThrowInput("reconstruct: channel power {} must be zero or positive", p);
    int width = frames[0].width, height = frames[0].height;
    for (std::size_t f = 0; f < frames.size(); ++f)
        if (frames[f].width != width || frames[f].height != height ||
            frames[f].size() != std::size_t(width) * height)
            ThrowInput("reconstruct: phase map {} is {} x {}, frame 0 is {} x {}", f, frames[f].width,
                       frames[f].height, width, height);

    // One padded grid serves every focus distance: sized for the farthest.
    double maxAbsZ = 0.0;
    for (double z : focus) maxAbsZ = std::max(maxAbsZ, std::abs(z));
    PaddedLayout layout =
        ChoosePaddedLayout(width, height, width, height, wavelength, maxAbsZ, pitch, padding);

    std::vector<RealPlane> intensity(focus.size(), RealPlane(width, height, 0.0f));
    ComplexPlane spectrum(layout.gridWidth, layout.gridHeight);
    ComplexPlane field;  // one focus distance propagates in place, in `spectrum`
    if (focus.size() > 1) field = ComplexPlane(layout.gridWidth, layout.gridHeight);
    for (std::size_t f = 0; f < frames.size(); ++f) {
        const float weight = power.empty() ? 1.0f : float(power[f]);
        if (weight == 0.0f) continue;  // the laser is off: black
        FillSlmField(frames[f], spectrum, layout.inX, layout.inY);
        propagator.Forward(spectrum);
        for (std::size_t k = 0; k < focus.size(); ++k) {
            ComplexPlane& out = focus.size() > 1 ? field : spectrum;
            propagator.FromSpectrum(spectrum, out, wavelength, focus[k], pitch, pupil, BandLimit::Matsushima,
                                    SamplingFor(padding));
            AccumulateIntensity(out, layout.outX, layout.outY, weight, intensity[k]);
        }
    }
    // Time multiplexing: the eye sees the frames' mean intensity.
    float scale = 1.0f / float(frames.size());
    for (RealPlane& plane : intensity)
        for (float& v : plane.data) v *= scale;
    return intensity;
}

std::vector<RgbPlanes> ReconstructFocalStack(const ChannelFrames& frames, const SlmSpec& slm,
                                             const ReconstructOptions& options, AsmPropagator& propagator) {
    slm.Validate("reconstruct");
    CheckFocus(options.focus);
    for (int c = 0; c < kChannels; ++c)
        for (std::size_t f = 0; f < frames[c].size(); ++f) {
            const RealPlane& p = frames[c][f];
            if (p.width != slm.width || p.height != slm.height || p.size() != std::size_t(p.width) * p.height)
                ThrowInput("reconstruct: phase map {} of channel {} is {} x {}, the SLM is {} x {}", f,
                           ChannelName(c), p.width, p.height, slm.width, slm.height);
        }
    const Pupil* pupil = options.pupil ? &*options.pupil : nullptr;

    std::vector<RgbPlanes> stack(options.focus.size());
    for (int c = 0; c < kChannels; ++c) {
        std::vector<RealPlane> planes;
        if (frames[c].empty()) {
            planes.assign(options.focus.size(), RealPlane(slm.width, slm.height, 0.0f));
        } else {
            planes = ReconstructChannel(frames[c], slm.wavelengths[c], slm.pitch, options.focus,
                                        options.padding, pupil, propagator, options.power[c]);
        }
        for (std::size_t k = 0; k < stack.size(); ++k) stack[k].channel[c] = std::move(planes[k]);
    }
    return stack;
}

ChannelPowers PowersFromEnergies(std::span<const std::array<double, kChannels>> energy) {
    double brightest = 0.0;
    for (const auto& e : energy)
        for (double v : e) brightest = std::max(brightest, v);
    ChannelPowers power;
    for (int c = 0; c < kChannels; ++c)
        for (const auto& e : energy) power[c].push_back(brightest > 0.0 ? e[c] / brightest : 0.0);
    return power;
}

RgbPlanes Reconstruct(const ChannelFrames& frames, const SlmSpec& slm, double focus, Padding padding,
                      const Pupil* pupil, AsmPropagator& propagator) {
    ReconstructOptions options;
    options.focus = {focus};
    options.padding = padding;
    if (pupil) options.pupil = *pupil;
    return std::move(ReconstructFocalStack(frames, slm, options, propagator)[0]);
}

namespace {

// The k-th smallest (0-based) of non-negative floats, exact. Their bit patterns order as the
// values do, so a histogram of the top 16 bits finds the bucket that holds rank k, and only
// that bucket's values are sorted. Two parallel passes instead of a serial nth_element.
float KthSmallestNonNegative(const std::vector<float>& values, std::size_t k) {
    constexpr int kBuckets = 1 << 16;
    const std::size_t n = values.size();
    const int chunks = std::max(1, std::min<int>(int(n / 65536) + 1, 2 * tbb::this_task_arena::max_concurrency()));
    std::vector<std::vector<uint32_t>> histograms(std::size_t(chunks), std::vector<uint32_t>(kBuckets, 0));
    auto bucket = [](float v) { return std::bit_cast<uint32_t>(v) >> 16; };
    tbb::parallel_for(0, chunks, [&](int c) {
        const std::size_t begin = n * std::size_t(c) / std::size_t(chunks), end = n * std::size_t(c + 1) / std::size_t(chunks);
        std::vector<uint32_t>& h = histograms[std::size_t(c)];
        for (std::size_t i = begin; i < end; ++i) ++h[bucket(values[i])];
    });
    std::size_t below = 0;
    uint32_t target = 0;
    for (; target < uint32_t(kBuckets); ++target) {
        std::size_t count = 0;
        for (const auto& h : histograms) count += h[target];
        if (below + count > k) break;
        below += count;
    }
    std::vector<float> inBucket;
    for (float v : values)
        if (bucket(v) == target) inBucket.push_back(v);
    std::nth_element(inBucket.begin(), inBucket.begin() + std::ptrdiff_t(k - below), inBucket.end());
    return inBucket[k - below];
}

}  // namespace

float DisplayWhiteLevel(const std::array<RealPlane, kChannels>& channels, double percentile) {
    if (!(percentile > 0.0 && percentile <= 100.0))
        ThrowInput("display percentile {} must be in (0, 100]", percentile);
    std::size_t n = 0;
    for (const RealPlane& p : channels) n = std::max(n, p.size());
    if (n == 0) return 0.0f;
    for (const RealPlane& p : channels) HOLO_CHECK(p.size() == 0 || p.size() == n);
    // The per-pixel maximum, clamped at 0 (NaN counts as 0): non-negative, as the selection needs.
    std::vector<float> brightest(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            float m = 0.0f;
            for (const RealPlane& p : channels)
                if (p.size() && p.data[i] > m) m = p.data[i];
            brightest[i] = m;
        }
    });
    std::size_t rank = std::size_t(std::ceil(percentile / 100.0 * double(n)));
    rank = std::clamp<std::size_t>(rank, 1, n) - 1;
    return KthSmallestNonNegative(brightest, rank);
}

float DisplayWhiteLevel(const RgbPlanes& image, double percentile) {
    return DisplayWhiteLevel(image.channel, percentile);
}

RgbPlanes ScaleForDisplay(const RgbPlanes& image, double percentile) {
    float white = DisplayWhiteLevel(image, percentile);
    RgbPlanes out = image;
    float scale = white > 0.0f ? 1.0f / white : 0.0f;
    for (RealPlane& p : out.channel)
        for (float& v : p.data) v = std::clamp(v * scale, 0.0f, 1.0f);
    return out;
}

}  // namespace holo
