#include "holo/pipeline/render.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <complex>
#include <cstdlib>
#include <memory>
#include <string>
#include <type_traits>

#include "holo/encode/double_phase.h"
#include "holo/encode/phase.h"
#include "holo/pipeline/sources.h"
#include "holo/project/assign_math.h"
#include "holo/propagate/asm.h"
#include "holo/util/error.h"

namespace holo {

namespace {
std::array<Lut, kChannels> LoadLuts(const RunOptions& options) {
    return {Lut::Load(options.encode.lutFiles[0]), Lut::Load(options.encode.lutFiles[1]),
            Lut::Load(options.encode.lutFiles[2])};
}
}  // namespace

FrameRenderer::FrameRenderer(const RunOptions& options, PointSource source)
    : options_(options),
      source_(std::move(source)),
      layout_(ChooseWrpLayout(options)),
      luts_(LoadLuts(options)),
      backend_(MakeFrameBackend(options_, layout_, luts_)) {}

FrameRenderer::~FrameRenderer() = default;
FrameRenderer::FrameRenderer(FrameRenderer&&) noexcept = default;
FrameRenderer& FrameRenderer::operator=(FrameRenderer&&) noexcept = default;

FrameResult FrameRenderer::Render(int frame, bool keepFields) { return RenderImpl(frame, keepFields, false); }

FrameResult FrameRenderer::Accumulate(int frame, bool keepFields) { return RenderImpl(frame, keepFields, true); }

void FrameRenderer::ResetAccumulation() { accumulated_ = 0; }

FrameResult FrameRenderer::RenderImpl(int frame, bool keepFields, bool accumulate) {
    FrameResult result;
    ScopedTimer total(&result.stats, "total");
    const SplatInput input = source_(frame, result.stats);
    Start(input, keepFields, accumulate, result);
    Finish(keepFields, result);
    total.Stop();
    return result;
}

namespace {
// Whether RenderSequence starts the next frame before it hands the current one over:
// HOLO_NEXT_FRAME_FIRST = "1" or "0", else where the backend's device works beside the host.
bool NextFrameFirst(const FrameBackend& backend) {
    return EnvironmentChoice("HOLO_NEXT_FRAME_FIRST", backend.DeviceBesideHost(),
                             "where the device works beside the host");
}
}  // namespace

void FrameRenderer::RenderSequence(int first, int count, bool keepFields,
                                   const std::function<void(int, FrameResult&)>& onFrame) {
    if (count <= 0) return;
    using Clock = std::chrono::steady_clock;
    auto since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
    // The next frame started (on a GPU: recorded and submitted) before this one is handed over,
    // so that onFrame (holo render's file writes) runs while the device works on it.
    const bool early = NextFrameFirst(*backend_);
    // A GPU backend: the next frame's points (its rays, on the host) while the device works on
    // this one. The CPU backend: nothing would overlap them (Submit does nothing), they would
    // only hold back this frame's result, and the first frame's total would hold two frames'
    // points; so the frame is handed over first (unless the next one starts early).
    const bool overlap = early || options_.render.backend != RenderBackend::Cpu;
    FrameResult current;
    Clock::time_point mark = Clock::now();
    SplatInput input = source_(first, current.stats);
    bool started = false;   // `current` was started early, during the previous frame's turn
    double handOverMs = 0;  // that previous frame's onFrame, inside `current`'s interval
    for (int n = 0; n < count; ++n) {
        if (!started) Start(input, keepFields, false, current);
        FrameResult next;
        const bool more = n + 1 < count;
        if (overlap && more) input = source_(first + n + 1, next.stats);
        Finish(keepFields, current);
        current.stats.AddTime("total", since(mark) - handOverMs);
        started = early && more;
        const Clock::time_point nextMark = Clock::now();
        if (started) Start(input, keepFields, false, next);
        const Clock::time_point handed = Clock::now();
        onFrame(first + n, current);
        handOverMs = started ? since(handed) : 0.0;
        mark = started ? nextMark : Clock::now();
        if (!overlap && more) input = source_(first + n + 1, next.stats);
        current = std::move(next);
    }
}

void FrameRenderer::Start(const SplatInput& given, bool keepFields, bool accumulate, FrameResult& result) {
    Stats& stats = result.stats;
    HOLO_CHECK(given.points != nullptr);
    // Points on the device only stay there where the backend takes them so; the first frame
    // where the planes are chosen from its points, and every other backend, download them.
    SplatInput input = given;
    const DevicePoints device{input.deviceCopy, input.visibilityWeighted, input.deviceOnly, input.deviceMasks};
    const bool choosing = !planes_ && PlanesNeedPoints(options_);
    std::optional<std::size_t> count;  // the source's, once finished
    if (input.download && (choosing || !backend_->TakesDevicePoints(device))) {
        if (input.finish) count = input.finish(stats);
        ScopedTimer timer(&stats, "download");
        input = input.download(stats, !backend_->ReadsDevicePoints());
        HOLO_CHECK(!input.download && input.points != nullptr);
    }
    const HologramPoints& points = *input.points;
    const uint16_t* masks = input.segmentMasks;

    if (!planes_) {
        ScopedTimer timer(&stats, "plan");
        planes_ = ChooseRecordingPlanes(options_, points, DefaultFrameCosts(options_));
        // "auto" may choose several planes: their memory is checked before they exist.
        if (options_.hologram.wrp == WrpMode::Auto && planes_->Count() > 1)
            CheckMemoryNeed(double(EstimateFrameBytes(WithPlanes(options_, *planes_))),
                            fmt::format("hologram.wrp = \"auto\" chose {} at render.points = {}",
                                        DescribePlanes(*planes_), options_.render.points));
        backend_->UsePlanes(*planes_);
    }
    kernel_ = KernelStats{};
    {
        ScopedTimer timer(&stats, "splat");
        if (input.deviceCopy)
            backend_->UseDevicePoints(input.download ? device
                                                     : DevicePoints{input.deviceCopy, input.visibilityWeighted});
        if (accumulate) backend_->NextSplatAccumulates();
        backend_->Splat(points, masks, kernel_);
    }
    if (accumulate) {
        backend_->Accumulate(accumulated_ == 0);
        ++accumulated_;
    }
    result.energy = backend_->WrpEnergy(points, masks, options_);
    {
        ScopedTimer timer(&stats, "propagate");
        backend_->Propagate();
    }
    {
        ScopedTimer timer(&stats, "encode");
        backend_->Submit(keepFields);
    }
    // The source's device work, left running while the splat was recorded, waited for now.
    if (input.finish && !count) count = input.finish(stats);
    stats.Count("points", int64_t(count ? *count : input.Count()));
}

void FrameRenderer::Finish(bool keepFields, FrameResult& result) {
    Stats& stats = result.stats;
    {
        ScopedTimer timer(&stats, "encode");
        backend_->Encode(result.levels, keepFields ? &result.fields : nullptr, stats);
    }
    if (const auto energy = backend_->EncodedWrpEnergy()) result.energy = *energy;
    stats.Count("fragments", int64_t(kernel_.fragments));
    stats.Count("recording_planes", planes_->Count());
    stats.labels["recording_planes"] = DescribePlanes(*planes_);
}

namespace {

// The reference backend: oneTBB and SIMD on the host, planes in host memory.
class CpuFrameBackend final : public FrameBackend {
  public:
    CpuFrameBackend(const RunOptions& options, const WrpLayout& layout, const std::array<Lut, kChannels>& luts)
        : options_(options), wrpLayout_(layout), layout_(layout), luts_(luts) {
        UsePlanes(PaperPlanes());  // until the frame renderer chooses
    }

    void UsePlanes(const RecordingPlanes& planes) override {
        planes_ = planes;
        layout_ = planes.onSlm ? SlmOnlyLayout(options_) : wrpLayout_;
        wrps_.clear();
        wrps_.resize(planes.depths.size() * kChannels);
    }

    void Splat(const HologramPoints& points, const uint16_t* masks, KernelStats& kernel) override {
        // The first frame's planes are fresh memory, zeroed as its pages are first touched:
        // made side by side rather than one after the other.
        tbb::parallel_for(std::size_t(0), wrps_.size(), [&](std::size_t n) {
            ComplexPlane& wrp = wrps_[n];
            if (wrp.width != layout_.grid.width || wrp.height != layout_.grid.height) {
                wrp = ComplexPlane(layout_.grid.width, layout_.grid.height);
                return;
            }
            // Cleared by every core: one pass over 25 MB per plane at the holoeye-luna size.
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, wrp.size(), std::size_t(1) << 16),
                              [&](const auto& r) {
                                  std::fill(wrp.data.begin() + std::ptrdiff_t(r.begin()),
                                            wrp.data.begin() + std::ptrdiff_t(r.end()), Complex(0.0f, 0.0f));
                              });
        });
        SplatPlanes(points, options_, layout_.grid, planes_.depths, wrps_, masks, &kernel);
    }

    void Propagate() override {
        if (planes_.onSlm) return;  // recorded on the SLM plane itself
        const std::size_t count = planes_.depths.size();
        for (int c = 0; c < kChannels; ++c) {
            std::vector<ComplexPlane*> channel;
            for (std::size_t k = 0; k < count; ++k) channel.push_back(&wrps_[k * kChannels + std::size_t(c)]);
            PropagatePlanesToSlm(channel, planes_.depths, c, options_);
        }
    }

    void Encode(std::array<std::vector<uint8_t>, kChannels>& levels, std::array<ComplexPlane, kChannels>* fields,
                Stats&) override {
        // The SLM fields are cut out of the propagated WRPs only when they are kept or the
        // double-phase coder needs them; the phase coder reads the SLM window in place.
        const bool cutFields = fields || options_.encode.doublePhase;
        std::array<ComplexPlane, kChannels> slm;
        if (cutFields)
            for (int c = 0; c < kChannels; ++c) slm[c] = SlmWindow(wrps_[c], layout_);
        // Each frame's levels are fresh buffers (new pages in the first frame): sized side by side.
        if (!options_.encode.doublePhase)
            tbb::parallel_for(0, kChannels, [&](int c) {
                levels[c].resize(std::size_t(layout_.slmWidth) * std::size_t(layout_.slmHeight));
            });
        for (int c = 0; c < kChannels; ++c) {
            if (options_.encode.doublePhase) {
                levels[c] = EncodeDoublePhase(slm[c], luts_[c]);
                continue;
            }
            EncodePhaseWindow(wrps_[c], layout_.windowX, layout_.windowY, layout_.slmWidth, layout_.slmHeight,
                              luts_[c], levels[c]);
        }
        if (fields) *fields = std::move(slm);
    }

    std::array<double, kChannels> WrpEnergy(const HologramPoints& points, const uint16_t* masks,
                                            const RunOptions& options) override {
        // Straight onto the SLM the plane keeps only what falls on the SLM, where the planes
        // keep every disk whole: the points' own energies then, as the other layouts record.
        if (planes_.onSlm) return EstimateWrpEnergy(points, masks, options);
        std::array<double, kChannels> energy{};
        for (std::size_t n = 0; n < wrps_.size(); ++n) energy[n % kChannels] += PlaneEnergy(wrps_[n]);
        return energy;
    }

    void Accumulate(bool first) override {
        // The planes are linear in the points: add this batch to the sum, propagate a copy.
        accumulation_.resize(wrps_.size());
        for (std::size_t n = 0; n < wrps_.size(); ++n) {
            ComplexPlane& sum = accumulation_[n];
            ComplexPlane& plane = wrps_[n];
            if (first || sum.width != plane.width || sum.height != plane.height) {
                sum = plane;
                continue;
            }
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sum.size(), std::size_t(1) << 16),
                              [&](const auto& r) {
                                  for (std::size_t i = r.begin(); i != r.end(); ++i) {
                                      sum.data[i] += plane.data[i];
                                      plane.data[i] = sum.data[i];
                                  }
                              });
        }
    }

  private:
    const RunOptions options_;
    const WrpLayout wrpLayout_;  // the WRP grid with its guard band
    WrpLayout layout_;           // the grid the planes use: wrpLayout_, or the SLM's for K = 0
    const std::array<Lut, kChannels> luts_;
    RecordingPlanes planes_;
    std::vector<ComplexPlane> wrps_;  // planes_ x channels, reused across frames
    std::vector<ComplexPlane> accumulation_;  // the sum of the planes of Accumulate() calls
};

}  // namespace

std::unique_ptr<FrameBackend> MakeCpuFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                                  const std::array<Lut, kChannels>& luts) {
    return std::make_unique<CpuFrameBackend>(options, layout, luts);
}

#if !HOLO_HAVE_VULKAN
std::string VulkanProblem() { return "this holo was built without the Vulkan backend (HOLO_VULKAN=OFF)"; }
std::string VulkanMeshProblem() { return VulkanProblem(); }
std::string VulkanDevicePrepareProblem() { return VulkanProblem(); }
bool VulkanDeviceIsCpu() { return false; }
#endif

std::unique_ptr<FrameBackend> MakeFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                               const std::array<Lut, kChannels>& luts) {
    if (options.render.backend == RenderBackend::Cpu) return MakeCpuFrameBackend(options, layout, luts);
#if HOLO_HAVE_VULKAN
    return MakeVulkanFrameBackend(options, layout, luts);
#else
    ThrowInput("render.backend = \"vulkan\": this holo was built without the Vulkan backend (HOLO_VULKAN=OFF; "
               "scripts/install-deps.sh --vulkan, then reconfigure)");
#endif
}

std::array<double, kChannels> FrameBackend::WrpEnergy(const HologramPoints& points, const uint16_t* segmentMasks,
                                                      const RunOptions& options) {
    return EstimateWrpEnergy(points, segmentMasks, options);
}

std::array<double, kChannels> EstimateWrpEnergy(const HologramPoints& points, const uint16_t* segmentMasks,
                                                const RunOptions& options) {
    const HologramOptions& h = options.hologram;
    const double p = options.slm.pitch;
    const bool paper = h.amplitude == AmplitudeRule::Paper;
    std::array<double, kChannels> tanThetaMax{};
    for (int c = 0; c < kChannels; ++c) tanThetaMax[c] = options.slm.TanThetaMax(c);
    // Chunks of blocks on all cores, each chunk's sum the sum of its blocks' in order, then the
    // chunks' in order: the same bytes for any thread count, and the device's
    // (SumWrpEnergyBlocks sums its blocks' energies so).
    const std::size_t blocks = (points.size() + kWrpEnergyBlock - 1) / kWrpEnergyBlock;
    const std::size_t chunks = (blocks + kWrpEnergyChunk - 1) / kWrpEnergyChunk;
    std::vector<std::array<double, kChannels>> partial(chunks);
    // The rule and the masks as constants of the loop (each of the four loops compiled alone).
    auto sum = [&](auto paperRule, auto masked) {
        tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
            std::array<double, kChannels> chunk{};
            const std::size_t lastBlock = std::min(blocks, (k + 1) * kWrpEnergyChunk);
            for (std::size_t b = k * kWrpEnergyChunk; b < lastBlock; ++b) {
                std::array<double, kChannels> block{};
                const std::size_t end = std::min(points.size(), (b + 1) * kWrpEnergyBlock);
                for (std::size_t i = b * kWrpEnergyBlock; i < end; ++i) {
                    const int c = points.channel[i];
                    if (c < 0 || c >= kChannels) continue;
                    double e = PointWrpEnergy(points.amplitude[i], points.depth[i], paperRule(), h.inverseR,
                                              h.radiusScale, tanThetaMax[c], p);
                    if (masked()) e *= double(std::popcount(segmentMasks[i])) / kDiskSegments;
                    block[c] += e;
                }
                for (int c = 0; c < kChannels; ++c) chunk[c] += block[c];
            }
            partial[k] = chunk;
        });
    };
    using Yes = std::true_type;
    using No = std::false_type;
    if (paper)
        segmentMasks ? sum(Yes{}, Yes{}) : sum(Yes{}, No{});
    else
        segmentMasks ? sum(No{}, Yes{}) : sum(No{}, No{});
    std::array<double, kChannels> energy{};
    for (const auto& chunk : partial)
        for (int c = 0; c < kChannels; ++c) energy[c] += chunk[c];
    return energy;
}

std::array<double, kChannels> SumWrpEnergyBlocks(const double* blocks, std::size_t count) {
    std::array<double, kChannels> energy{};
    for (std::size_t first = 0; first < count; first += kWrpEnergyChunk) {
        std::array<double, kChannels> chunk{};
        for (std::size_t b = first; b < std::min(count, first + kWrpEnergyChunk); ++b)
            for (int c = 0; c < kChannels; ++c) chunk[c] += blocks[b * kChannels + std::size_t(c)];
        for (int c = 0; c < kChannels; ++c) energy[c] += chunk[c];
    }
    return energy;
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

void CountPropagatorSetup(Stats& stats) {
    const AsmStats asm_ = SharedPropagator().Stats();
    stats.Count("fft_plans_estimated", asm_.fft.plansEstimated);
    stats.Count("fft_plans_measured", asm_.fft.plansMeasured);
    stats.Count("fft_plans_from_wisdom", asm_.fft.plansFromWisdom);
    stats.Count("transfers_built", asm_.transfersBuilt);
    stats.Count("transfers_loaded", asm_.transfersLoaded);
    stats.Count("transfers_reused", asm_.transfersReused);
}

std::size_t EstimateFrameBytes(const RunOptions& options) {
    const WrpLayout layout = ChooseWrpLayout(options);
    const std::size_t grid = std::size_t(layout.grid.width) * std::size_t(layout.grid.height);
    const std::size_t slm = std::size_t(options.slm.width) * std::size_t(options.slm.height);
    // The transform grid: the WRP's own, or the linear padding's WRP + SLM - 1.
    std::size_t fft = grid;
    if (options.propagate.padding == Padding::Linear) {
        const PaddedLayout padded = ChoosePaddedLayout(layout.grid.width, layout.grid.height, options.slm.width,
                                                       options.slm.height, options.slm.wavelengths[0],
                                                       options.hologram.wrpDistance, options.slm.pitch, Padding::Linear);
        fft = std::size_t(padded.gridWidth) * std::size_t(padded.gridHeight);
    }
    const std::size_t planes = std::size_t(MostRecordingPlanes(options));
    // Per plane and channel a WRP and its transfer function (complex64, the latter at most
    // the propagator's cache); the padded grid and spectrum sum; three SLM fields and their
    // levels; per point ~ 200 bytes over the scene and hologram buffers, occlusion masks and
    // tile bins.
    const std::size_t transfers = std::min(planes * kChannels * fft * 8, AsmSettings{}.transferCacheBytes);
    return planes * kChannels * grid * 8 + transfers + 2 * fft * 8 + kChannels * slm * 9 +
           std::size_t(options.render.points) * 200;
}

}  // namespace holo
