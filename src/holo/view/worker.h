// The render worker of `holo view`: a thread that owns the FrameRenderer and the
// reconstruction, renders frame after frame while nothing changes, averages the
// reconstructions of all frames so far (progressive refinement), and publishes the images
// for the window. A new Snapshot restarts it (a new hologram generation: new holograms) or
// refocuses it (a new reconstruction generation only: the kept phase maps are reconstructed
// again at the new focus and pupil, nothing is re-rendered). Between stages the worker
// compares the generation it works for with the newest submitted one and abandons stale work.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "holo/encode/lut.h"
#include "holo/io/image.h"
#include "holo/pipeline/render.h"
#include "holo/util/stats.h"
#include "holo/view/state.h"

namespace holo::view {

// Makes the point source for the holograms' options (the CLI passes MakePointSource
// with the viewer's --input). Called on the worker thread at every restart.
using SourceFactory = std::function<PointSource(const RunOptions&)>;

// One rendered frame: the three channels' 8-bit phase levels, W x H each.
struct HologramFrame {
    int frame = 0;  // frame index f: its random choices derive from (seed, f)
    int width = 0, height = 0;
    std::array<std::vector<uint8_t>, kChannels> levels;
    std::array<double, kChannels> energy{};  // each channel's WRP energy (FrameResult::energy)
    std::size_t Bytes() const { return levels[0].size() + levels[1].size() + levels[2].size(); }
};
using HologramFramePtr = std::shared_ptr<const HologramFrame>;

// What the worker publishes after each reconstructed frame.
struct ViewImages {
    uint64_t serial = 0;  // increases with every publication
    uint64_t hologramGeneration = 0, reconstructionGeneration = 0;
    Image reconstruction;     // RGB8 sRGB, scaled for display (ScaleForDisplay's rule)
    HologramFramePtr latest;  // the frame just reconstructed (for the phase panel)
    Image phasePanel;         // RGBA: PhasePanelImage(*latest, phasePanelView, 4)
    PhaseView phasePanelView = PhaseView::PackedRgb;
    std::vector<HologramFramePtr> holograms;  // frames 0 .. n_h - 1 as far as rendered
    RunOptions options;                       // what the holograms were rendered with
    double focus = 0.0;
    int accumulated = 0;           // frames averaged into `reconstruction`
    int rendered = 0;              // frames rendered since the last restart
    bool idle = false;             // the accumulation limit is reached: nothing more to do
    Stats frameStats;              // the last frame: the pipeline's stages, reconstruct, display
    double framesPerSecond = 0.0;  // publications per second over the last two seconds
    std::string error;             // why nothing can be rendered (bad input), else empty
};

// Kept phase maps beyond the n_h frames of the hologram set, for refocusing without
// re-rendering: up to this many bytes.
inline constexpr std::size_t kReplayBudgetBytes = std::size_t(384) << 20;

class RenderWorker {
  public:
    explicit RenderWorker(SourceFactory factory);
    ~RenderWorker();  // abandons the current work and joins the thread
    RenderWorker(const RenderWorker&) = delete;
    RenderWorker& operator=(const RenderWorker&) = delete;

    // The newest state; older pending snapshots are dropped.
    void Submit(const Snapshot& snapshot);
    // Swaps the newest publication into `images` when it is newer than images.serial
    // (triple buffer: no image is copied). Returns whether it did.
    bool Poll(ViewImages& images);

    struct Counters {
        int64_t framesRendered = 0;   // FrameRenderer::Render calls that completed
        int64_t framesAbandoned = 0;  // pieces of work dropped because the state moved on
        int64_t reconstructions = 0;  // frames reconstructed (new and replayed)
        int64_t replays = 0;          // kept frames reconstructed again after a refocus
        int64_t restarts = 0;         // renderers made (one per hologram generation)
        int64_t publications = 0;
    };
    Counters GetCounters() const;
    // Blocks until the worker has nothing to do for the newest snapshot (or the timeout in
    // seconds passes); for tests and --frames-then-exit. Returns whether it is idle.
    bool WaitIdle(double timeoutSeconds);

  private:
    struct Job;
    void Run();
    bool Stale(uint64_t hologramGeneration, uint64_t reconstructionGeneration, bool hologramOnly) const;

    SourceFactory factory_;
    mutable std::mutex mutex_;
    std::condition_variable wake_, idleChanged_;
    Snapshot pending_;
    bool hasPending_ = false, stop_ = false, idle_ = true;
    std::atomic<uint64_t> newestHologram_{0}, newestReconstruction_{0};

    std::mutex publishMutex_;
    std::unique_ptr<ViewImages> back_, middle_;
    bool middleFresh_ = false;

    mutable std::mutex countersMutex_;
    Counters counters_;
    std::thread thread_;
};

// Adds one channel's reconstruction |U|^2 at focus z to `sum` (the SLM's size): the SLM
// field exp(j phi(level)) through the channel's LUT, in the SLM window of the WRP grid of
// `layout` with zeros around it, propagated by +z (band-limited ASM, `pupil` in the Fourier
// plane), cropped to the window. The WRP's guard band, z_w tan(theta_max) / p for the
// longest wavelength, keeps the convolution linear for every z up to z_w (FocusRange), and
// the transform size is the one the hologram propagation planned already. `grid` is scratch.
// `power`: the channel's laser power for this frame (DESIGN.md "Colour and amplitude").
void AddReconstruction(std::span<const uint8_t> levels, const Lut& lut, const WrpLayout& layout,
                       double wavelength, double z, const Pupil* pupil, ComplexPlane& grid, RealPlane& sum,
                       AsmPropagator& propagator = SharedPropagator(), float power = 1.0f);

// RGBA8 sRGB image of the accumulated intensity (any positive scale; alpha 255): white at the
// 99.5th percentile of the per-pixel channel maximum, as ScaleForDisplay, through a
// 4096-entry sRGB table instead of a pow per sample.
void DisplayImage(const std::array<RealPlane, kChannels>& intensity, Image& out);

// The phase panel's (and the SLM window's) image of a frame: packed RGB, or one channel as
// grey on R, G and B; 3 channels, or 4 with alpha 255 (for textures).
Image PhasePanelImage(const HologramFrame& frame, PhaseView view, int channels = 3);

}  // namespace holo::view
