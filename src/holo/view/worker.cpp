#include "holo/view/worker.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <deque>

#include "holo/encode/phase.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/util/error.h"

namespace holo::view {

namespace {

using Clock = std::chrono::steady_clock;

// The render threads' nice value (the window's thread keeps the process's).
constexpr int kWorkerNice = 5;

// Thrown between stages when the state has moved on.
struct Cancelled {};

double Milliseconds(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

}  // namespace

// Everything the worker keeps for one hologram generation.
struct RenderWorker::Job {
    Snapshot snapshot;
    std::unique_ptr<FrameRenderer> renderer;
    std::vector<Lut> luts;
    std::vector<HologramFramePtr> kept;  // frames 0, 1, ... in order; the first n_h always
    std::size_t keptBytes = 0;
    std::size_t replay = 0;                // kept[replay] is the next kept frame to reconstruct
    int nextFrame = 0;                     // the next frame index to render
    std::array<RealPlane, kChannels> sum;  // intensity summed over the accumulated frames
    ComplexPlane grid;                     // the reconstruction's transform, reused
    int accumulated = 0;
    // The colour balance's unit: the brightest channel's WRP energy of the first frame
    // rendered (DESIGN.md "Colour and amplitude"; reconstruct.channel_power).
    double energyReference = 0.0;
    Stats lastRender;  // the last rendered frame's stages
    std::string error;

    int Limit() const { return std::max(snapshot.maxAccumulate, snapshot.options.render.frames); }
    bool HasWork() const {
        if (!error.empty()) return false;
        return replay < kept.size() || accumulated < Limit();
    }
    void ResetAccumulation() {
        for (RealPlane& plane : sum) std::fill(plane.data.begin(), plane.data.end(), 0.0f);
        accumulated = 0;
        replay = 0;
    }
};

RenderWorker::RenderWorker(SourceFactory factory)
    : factory_(std::move(factory)),
      back_(std::make_unique<ViewImages>()),
      middle_(std::make_unique<ViewImages>()) {
    thread_ = std::thread([this] { Run(); });
}

RenderWorker::~RenderWorker() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    // Any work in flight sees a generation that matches nothing and stops at its next check.
    newestHologram_ = ~uint64_t(0);
    wake_.notify_all();
    thread_.join();
}

void RenderWorker::Submit(const Snapshot& snapshot) {
    {
        std::lock_guard lock(mutex_);
        pending_ = snapshot;
        hasPending_ = true;
        idle_ = false;
    }
    newestHologram_ = snapshot.hologramGeneration;
    newestReconstruction_ = snapshot.reconstructionGeneration;
    wake_.notify_all();
}

bool RenderWorker::Poll(ViewImages& images) {
    std::lock_guard lock(publishMutex_);
    if (!middleFresh_ || middle_->serial <= images.serial) return false;
    std::swap(*middle_, images);
    middleFresh_ = false;
    return true;
}

RenderWorker::Counters RenderWorker::GetCounters() const {
    std::lock_guard lock(countersMutex_);
    return counters_;
}

bool RenderWorker::WaitIdle(double timeoutSeconds) {
    std::unique_lock lock(mutex_);
    return idleChanged_.wait_for(lock, std::chrono::duration<double>(timeoutSeconds),
                                 [&] { return idle_ && !hasPending_; });
}

bool RenderWorker::Stale(uint64_t hologramGeneration, uint64_t reconstructionGeneration,
                         bool hologramOnly) const {
    if (newestHologram_.load() != hologramGeneration) return true;
    return !hologramOnly && newestReconstruction_.load() != reconstructionGeneration;
}

void RenderWorker::Run() {
    // The window's thread comes first: the render threads (this one, and the TBB and FFTW
    // threads it starts, which inherit the value) run at a lower priority, so that a slow
    // frame never makes the window stutter. Linux keeps nice values per thread.
    setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), kWorkerNice);
    std::unique_ptr<Job> job;
    uint64_t serial = 0;
    std::deque<Clock::time_point> published;  // publication times over the last two seconds
    auto count = [&](auto member) {
        std::lock_guard lock(countersMutex_);
        ++(counters_.*member);
    };

    while (true) {
        // ---- Wait for a snapshot or for work left in the current one ----
        Snapshot next;
        bool fresh = false;
        {
            std::unique_lock lock(mutex_);
            auto ready = [&] { return stop_ || hasPending_ || (job && job->HasWork()); };
            if (!ready()) {
                idle_ = true;
                idleChanged_.notify_all();
                wake_.wait(lock, ready);
            }
            if (stop_) return;
            idle_ = false;
            if (hasPending_) {
                next = std::move(pending_);
                hasPending_ = false;
                fresh = true;
            }
        }

        // ---- Apply the snapshot: restart, refocus, or just new limits ----
        if (fresh) {
            if (!job || next.hologramGeneration != job->snapshot.hologramGeneration) {
                auto restarted = std::make_unique<Job>();
                restarted->snapshot = std::move(next);
                job = std::move(restarted);
                count(&Counters::restarts);
                try {
                    const RunOptions& options = job->snapshot.options;
                    // The points are the first stage: a restart during it abandons the frame
                    // before the splat (FrameRenderer cannot be interrupted once it splats).
                    PointSource source = factory_(options);
                    const uint64_t generation = job->snapshot.hologramGeneration;
                    PointSource checked = [this, source = std::move(source), generation](
                                              int frame, Stats& stats) {
                        SplatInput input = source(frame, stats);
                        if (newestHologram_.load() != generation) throw Cancelled{};
                        return input;
                    };
                    job->renderer = std::make_unique<FrameRenderer>(options, std::move(checked));
                    for (int c = 0; c < kChannels; ++c)
                        job->luts.push_back(Lut::Load(options.encode.lutFiles[c]));
                    for (RealPlane& plane : job->sum)
                        plane = RealPlane(options.slm.width, options.slm.height);
                } catch (const std::exception& e) {
                    job->error = e.what();
                }
            } else {
                bool refocus = next.reconstructionGeneration != job->snapshot.reconstructionGeneration;
                job->snapshot = std::move(next);
                if (refocus) job->ResetAccumulation();
            }
            if (!job->error.empty()) {
                // Publish the error once so that the window can show it.
                std::lock_guard lock(publishMutex_);
                back_->serial = ++serial;
                back_->hologramGeneration = job->snapshot.hologramGeneration;
                back_->reconstructionGeneration = job->snapshot.reconstructionGeneration;
                back_->error = job->error;
                back_->idle = true;
                std::swap(back_, middle_);
                middleFresh_ = true;
            }
            continue;  // a newer snapshot may be pending already
        }
        if (!job || !job->HasWork()) continue;

        // ---- One step: reconstruct a kept frame again, or render a new one ----
        Job& j = *job;
        const Snapshot& s = j.snapshot;
        const uint64_t hologramGen = s.hologramGeneration, reconstructionGen = s.reconstructionGeneration;
        const RunOptions& options = s.options;
        const int width = options.slm.width, height = options.slm.height;
        Stats stats;
        HologramFramePtr frame;
        try {
            const auto stepStart = Clock::now();
            if (j.replay < j.kept.size()) {
                frame = j.kept[j.replay++];
                count(&Counters::replays);
            } else {
                if (Stale(hologramGen, reconstructionGen, true)) throw Cancelled{};
                FrameResult result = j.renderer->Render(j.nextFrame, false);
                if (Stale(hologramGen, reconstructionGen, true)) throw Cancelled{};
                count(&Counters::framesRendered);
                auto made = std::make_shared<HologramFrame>();
                made->frame = j.nextFrame++;
                made->width = width;
                made->height = height;
                made->levels = std::move(result.levels);
                made->energy = result.energy;
                frame = made;
                j.lastRender = std::move(result.stats);
                // The hologram set (n_h frames) is always kept; more within the budget.
                if (int(j.kept.size()) < options.render.frames ||
                    j.keptBytes + frame->Bytes() <= kReplayBudgetBytes) {
                    j.kept.push_back(frame);
                    j.keptBytes += frame->Bytes();
                    j.replay = j.kept.size();
                }
            }
            stats = j.lastRender;

            // Reconstruct: each channel's SLM field propagated to the focus plane.
            {
                const auto start = Clock::now();
                const Pupil* pupil = s.pupil ? &*s.pupil : nullptr;
                if (!(j.energyReference > 0.0))
                    j.energyReference = *std::max_element(frame->energy.begin(), frame->energy.end());
                const bool hologramPower = options.reconstruct.channelPower == ChannelPower::Hologram;
                for (int c = 0; c < kChannels; ++c) {
                    if (Stale(hologramGen, reconstructionGen, false)) throw Cancelled{};
                    const double power = !hologramPower            ? 1.0
                                         : j.energyReference > 0.0 ? frame->energy[c] / j.energyReference
                                                                   : 0.0;
                    if (power == 0.0) continue;  // the channel's laser is off: black
                    AddReconstruction(frame->levels[c], j.luts[c], j.renderer->Layout(),
                                      options.slm.wavelengths[c], s.focus, pupil, j.grid, j.sum[c],
                                      SharedPropagator(), float(power));
                }
                ++j.accumulated;
                count(&Counters::reconstructions);
                stats.AddTime("reconstruct", Milliseconds(start));
            }

            // Publish into the back buffer, then swap it with the middle one.
            ViewImages& out = *back_;
            {
                const auto start = Clock::now();
                DisplayImage(j.sum, out.reconstruction);
                out.phasePanel = PhasePanelImage(*frame, s.phaseView, 4);
                out.phasePanelView = s.phaseView;
                stats.AddTime("display", Milliseconds(start));
            }
            stats.AddTime("step", Milliseconds(stepStart));
            const auto now = Clock::now();
            published.push_back(now);
            while (published.size() > 2 && now - published.front() > std::chrono::seconds(2))
                published.pop_front();
            double seconds = std::chrono::duration<double>(published.back() - published.front()).count();
            out.hologramGeneration = hologramGen;
            out.reconstructionGeneration = reconstructionGen;
            out.latest = frame;
            out.holograms.assign(j.kept.begin(),
                                 j.kept.begin() + std::min<std::ptrdiff_t>(std::ptrdiff_t(j.kept.size()),
                                                                           options.render.frames));
            out.options = options;
            out.focus = s.focus;
            out.accumulated = j.accumulated;
            out.rendered = j.nextFrame;
            out.idle = !j.HasWork();
            out.frameStats = std::move(stats);
            out.framesPerSecond = seconds > 0.0 ? double(published.size() - 1) / seconds : 0.0;
            out.error.clear();
            {
                std::lock_guard lock(publishMutex_);
                out.serial = ++serial;
                std::swap(back_, middle_);
                middleFresh_ = true;
            }
            count(&Counters::publications);
        } catch (const Cancelled&) {
            count(&Counters::framesAbandoned);
        } catch (const std::exception& e) {
            j.error = e.what();
            std::lock_guard lock(publishMutex_);
            back_->serial = ++serial;
            back_->error = j.error;
            back_->idle = true;
            std::swap(back_, middle_);
            middleFresh_ = true;
        }
    }
}

void AddReconstruction(std::span<const uint8_t> levels, const Lut& lut, const WrpLayout& layout,
                       double wavelength, double z, const Pupil* pupil, ComplexPlane& grid, RealPlane& sum,
                       AsmPropagator& propagator, float power) {
    const int width = layout.slmWidth, height = layout.slmHeight;
    HOLO_CHECK(levels.size() == std::size_t(width) * std::size_t(height));
    HOLO_CHECK(sum.width == width && sum.height == height);
    if (grid.width != layout.grid.width || grid.height != layout.grid.height)
        grid = ComplexPlane(layout.grid.width, layout.grid.height);
    // exp(j phi(g)) for the 256 levels: one table look-up per pixel.
    Complex unit[Lut::kLevels];
    for (int g = 0; g < Lut::kLevels; ++g)
        unit[g] = Complex(float(std::cos(lut.Phase(g))), float(std::sin(lut.Phase(g))));
    const int x0 = layout.windowX, y0 = layout.windowY;
    tbb::parallel_for(tbb::blocked_range<int>(0, grid.height, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) {
            Complex* row = &grid.data[std::size_t(j) * grid.width];
            const int slmRow = j - y0;
            if (slmRow < 0 || slmRow >= height) {
                std::fill(row, row + grid.width, Complex(0.0f));
                continue;
            }
            std::fill(row, row + x0, Complex(0.0f));
            const uint8_t* level = &levels[std::size_t(slmRow) * width];
            for (int i = 0; i < width; ++i) row[x0 + i] = unit[level[i]];
            std::fill(row + x0 + width, row + grid.width, Complex(0.0f));
        }
    });
    propagator.PropagateInPlace(grid, wavelength, z, layout.grid.pitch, pupil);
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) {
            const Complex* u = &grid.data[std::size_t(j + y0) * grid.width + x0];
            float* out = &sum.data[std::size_t(j) * width];
            for (int i = 0; i < width; ++i) out[i] += power * std::norm(u[i]);
        }
    });
}

void DisplayImage(const std::array<RealPlane, kChannels>& intensity, Image& out) {
    // The white level of ScaleForDisplay: the 99.5th percentile of the per-pixel maximum over
    // the channels.
    const float white = DisplayWhiteLevel(intensity);
    const int width = intensity[0].width, height = intensity[0].height;
    // RGBA: what a GL texture stores, so that the upload is a copy.
    if (out.width != width || out.height != height || out.channels != 4 || out.bitDepth != 8)
        out = Image(width, height, 4, 8);
    // sRGB of v in [0, 1] on 4096 steps: finer than the 8-bit output's steps everywhere
    // except the first few levels of the linear toe, where 1/4096 is 0.8 levels.
    constexpr int kSteps = 4096;
    static const std::array<uint8_t, kSteps + 1> table = [] {
        std::array<uint8_t, kSteps + 1> t{};
        for (int i = 0; i <= kSteps; ++i) t[i] = uint8_t(SrgbEncode(double(i) / kSteps) * 255.0 + 0.5);
        return t;
    }();
    const float scale = white > 0.0f ? float(kSteps) / white : 0.0f;
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int j = rows.begin(); j != rows.end(); ++j) {
            uint8_t* row = &out.data8[std::size_t(j) * width * 4];
            for (int c = 0; c < kChannels; ++c) {
                const float* src = &intensity[c].data[std::size_t(j) * width];
                for (int i = 0; i < width; ++i) {
                    float v = std::clamp(src[i] * scale + 0.5f, 0.0f, float(kSteps));
                    row[i * 4 + c] = table[int(v)];
                }
            }
            for (int i = 0; i < width; ++i) row[i * 4 + 3] = 255;
        }
    });
}

Image PhasePanelImage(const HologramFrame& frame, PhaseView view, int channels) {
    HOLO_CHECK(channels == 3 || channels == 4);
    const int w = frame.width, h = frame.height;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    Image image(w, h, channels, 8);
    const int single = view == PhaseView::Red ? 0 : view == PhaseView::Green ? 1 : 2;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const auto& range) {
        for (std::size_t p = range.begin(); p != range.end(); ++p) {
            uint8_t* out = &image.data8[p * channels];
            if (view == PhaseView::PackedRgb) {
                // R, G, B hold the red, green and blue channels' maps (PackPhaseRgb).
                out[0] = frame.levels[0][p], out[1] = frame.levels[1][p], out[2] = frame.levels[2][p];
            } else {
                out[0] = out[1] = out[2] = frame.levels[single][p];
            }
            if (channels == 4) out[3] = 255;
        }
    });
    return image;
}

}  // namespace holo::view
