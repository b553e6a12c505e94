#include "holo/pipeline/render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <complex>
#include <memory>

#include "holo/encode/double_phase.h"
#include "holo/encode/phase.h"
#include "holo/util/error.h"

namespace holo {

namespace {
std::array<Lut, kChannels> LoadLuts(const RunOptions& options) {
    return {Lut::Load(options.encode.lutFiles[0]), Lut::Load(options.encode.lutFiles[1]),
            Lut::Load(options.encode.lutFiles[2])};
}
}  // namespace

FrameRenderer::FrameRenderer(const RunOptions& options, PointSource source)
    : options_(options), source_(std::move(source)), layout_(ChooseWrpLayout(options)), luts_(LoadLuts(options)) {}

FrameResult FrameRenderer::Render(int frame, bool keepFields) { return RenderImpl(frame, keepFields, false); }

FrameResult FrameRenderer::Accumulate(int frame, bool keepFields) { return RenderImpl(frame, keepFields, true); }

void FrameRenderer::ResetAccumulation() {
    for (ComplexPlane& plane : accumulation_) plane = ComplexPlane();
    accumulated_ = 0;
}

FrameResult FrameRenderer::RenderImpl(int frame, bool keepFields, bool accumulate) {
    FrameResult result;
    Stats& stats = result.stats;
    ScopedTimer total(&stats, "total");
    SplatInput input = source_(frame, stats);
    HOLO_CHECK(input.points != nullptr);
    const HologramPoints& points = *input.points;
    const uint16_t* masks = input.segmentMasks;

    KernelStats kernel;
    for (int c = 0; c < kChannels; ++c) {
        ComplexPlane& wrp = wrps_[c];
        if (wrp.width != layout_.grid.width || wrp.height != layout_.grid.height) {
            wrp = ComplexPlane(layout_.grid.width, layout_.grid.height);
            continue;
        }
        // Cleared by every core: one pass over 25 MB per channel at the holoeye-luna size.
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, wrp.size(), std::size_t(1) << 16),
                          [&](const auto& r) {
                              std::fill(wrp.data.begin() + std::ptrdiff_t(r.begin()),
                                        wrp.data.begin() + std::ptrdiff_t(r.end()), Complex(0.0f, 0.0f));
                          });
    }
    {
        ScopedTimer timer(&stats, "splat");
        SplatFrame(points, options_, layout_, wrps_, masks, &kernel);
    }
    if (accumulate) {
        // The WRP is linear in the points: add this batch to the sum, propagate a copy.
        for (int c = 0; c < kChannels; ++c) {
            ComplexPlane& sum = accumulation_[c];
            if (sum.width != wrps_[c].width || sum.height != wrps_[c].height) {
                sum = wrps_[c];
            } else {
                for (std::size_t i = 0; i < sum.size(); ++i) sum.data[i] += wrps_[c].data[i];
                std::copy(sum.data.begin(), sum.data.end(), wrps_[c].data.begin());
            }
        }
        ++accumulated_;
    }
    for (int c = 0; c < kChannels; ++c) result.energy[c] = PlaneEnergy(wrps_[c]);
    // The SLM fields are cut out of the propagated WRPs only when they are kept or the
    // double-phase coder needs them; the phase coder reads the SLM window in place.
    const bool cutFields = keepFields || options_.encode.doublePhase;
    std::array<ComplexPlane, kChannels> slm;
    {
        ScopedTimer timer(&stats, "propagate");
        for (int c = 0; c < kChannels; ++c) {
            PropagateWrpToSlm(wrps_[c], c, options_);
            if (cutFields) slm[c] = SlmWindow(wrps_[c], layout_);
        }
    }
    {
        ScopedTimer timer(&stats, "encode");
        for (int c = 0; c < kChannels; ++c) {
            if (options_.encode.doublePhase) {
                result.levels[c] = EncodeDoublePhase(slm[c], luts_[c]);
                continue;
            }
            result.levels[c].resize(std::size_t(layout_.slmWidth) * std::size_t(layout_.slmHeight));
            EncodePhaseWindow(wrps_[c], layout_.windowX, layout_.windowY, layout_.slmWidth, layout_.slmHeight,
                              luts_[c], result.levels[c]);
        }
    }
    if (keepFields) result.fields = std::move(slm);
    stats.Count("points", int64_t(points.size()));
    stats.Count("fragments", int64_t(kernel.fragments));
    total.Stop();
    return result;
}

double PlaneEnergy(const ComplexPlane& plane) {
    constexpr std::size_t kBlock = std::size_t(1) << 16;
    const std::size_t blocks = (plane.size() + kBlock - 1) / kBlock;
    std::vector<double> partial(blocks, 0.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks), [&](const auto& r) {
        for (std::size_t b = r.begin(); b < r.end(); ++b) {
            const std::size_t end = std::min(plane.size(), (b + 1) * kBlock);
            double sum = 0.0;
            for (std::size_t i = b * kBlock; i < end; ++i) sum += double(std::norm(plane.data[i]));
            partial[b] = sum;
        }
    });
    double total = 0.0;
    for (double v : partial) total += v;
    return total;
}

PointSource FixedPoints(HologramPoints points) {
    auto shared = std::make_shared<HologramPoints>(std::move(points));
    return [shared](int, Stats&) { return SplatInput{shared.get(), nullptr}; };
}

std::size_t EstimateFrameBytes(const RunOptions& options) {
    WrpLayout layout = ChooseWrpLayout(options);
    std::size_t grid = std::size_t(layout.grid.width) * std::size_t(layout.grid.height);
    std::size_t slm = std::size_t(options.slm.width) * std::size_t(options.slm.height);
    // Three WRPs, three SLM fields, transfer functions, levels; per point ~ 200 bytes over the
    // scene and hologram buffers, occlusion masks and tile bins.
    return 3 * grid * 8 * 2 + 3 * slm * 9 + 3 * grid * 8 + std::size_t(options.render.points) * 200;
}

}  // namespace holo
