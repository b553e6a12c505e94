// One frame of holograms, end to end after the points exist: splat the three channels onto
// their WRPs, propagate each to the SLM, encode phase-only 8-bit through the LUTs
// (DESIGN.md "The pipeline"). The points come from a source: a scene (scatter, shade,
// assign, project, occlusion) or a hologram-space point cloud.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/encode/lut.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/hologram.h"
#include "holo/util/stats.h"

namespace holo {

// A frame's points as the splat stage reads them; the source owns the buffers, which stay
// valid until its next call.
struct SplatInput {
    const HologramPoints* points = nullptr;
    const uint16_t* segmentMasks = nullptr;  // per point visible segments; nullptr: all visible
    // FramePoints::deviceCopy when the points (and the masks, where given) are still those the
    // device's projection and occlusion rays left on the device, unchanged on the host but for
    // visibilityWeighted; else 0.
    uint64_t deviceCopy = 0;
    // The host's amplitudes are multiplied by VisibilityWeight of their masks
    // (render.visibility_weight, ApplyVisibilityWeights), the device copy's are not.
    bool visibilityWeighted = false;
    // Where the points are on the device only (deviceCopy set, FramePoints::deviceOnly): *points
    // is empty and segmentMasks null, deviceOnly is their count and deviceMasks whether their
    // masks are there too (render.occlusion); `download` brings both to the host (the weights
    // applied as above) and returns the input as it then is. Empty where the host has them.
    std::size_t deviceOnly = 0;
    bool deviceMasks = false;
    // The download adds its counts and device time to the frame's stats. everyFrame: the
    // backend never reads the device's points (FrameBackend::ReadsDevicePoints), so that every
    // frame will be downloaded; the source may then bring the next frames' points with their
    // projection instead (ScenePointSource: in the rays' one submission).
    std::function<SplatInput(Stats& stats, bool everyFrame)> download = nullptr;
    // Where the source's device work is still running (the GPU's rays, not yet waited for:
    // FramePoints::projectionPending), deviceOnly is the points' bound and the splat reads
    // their count on the device; `finish`, called once the splat is recorded (or before a
    // download), waits for that work, adds the source's stage figures to the frame's stats
    // and returns the points' count.
    std::function<std::size_t(Stats& stats)> finish = nullptr;

    std::size_t Count() const { return download ? deviceOnly : points->size(); }
};

// Produces frame f's points, adding its stage times (scatter, shade, ...) to stats.
using PointSource = std::function<SplatInput(int frame, Stats& stats)>;

struct FrameResult {
    std::array<std::vector<uint8_t>, kChannels> levels;  // W x H phase levels per channel
    std::array<ComplexPlane, kChannels> fields;          // SLM fields when kept
    // The energy each channel's WRP received, sum |U|^2 over the grid (DESIGN.md "Colour and
    // amplitude"): the colour balance that travels beside the phase-only maps. Units are the
    // run's own (one point of unit amplitude puts 1 on the plane under hologram.amplitude =
    // "energy"); only ratios matter (ChannelPowers).
    std::array<double, kChannels> energy{};
    Stats stats;
};

// Sum of |U|^2 over a plane, in double, the same bytes for any thread count (fixed blocks
// summed in order).
double PlaneEnergy(const ComplexPlane& plane);

class FrameRenderer {
  public:
    // Throws InputError naming render.backend when that backend cannot run here.
    FrameRenderer(const RunOptions& options, PointSource source);
    ~FrameRenderer();
    FrameRenderer(FrameRenderer&&) noexcept;
    FrameRenderer& operator=(FrameRenderer&&) noexcept;
    // Renders frame f; keepFields keeps the complex SLM fields (for --save-field).
    FrameResult Render(int frame, bool keepFields);
    // Progressive refinement: adds frame f's points to the accumulated WRPs and returns the
    // phase maps of the accumulation (superposition: the same field as all batches at once).
    FrameResult Accumulate(int frame, bool keepFields);
    // Frames first .. first + count - 1, each handed to onFrame in order (the same results as
    // Render). On a GPU backend the next frame's points are made while the backend finishes the
    // current frame (its rays on the host overlap the device's splat, propagation and
    // encoding); on the CPU, after the current frame is handed over. Where the backend's device
    // works beside the host (FrameBackend::DeviceBesideHost: a GPU, not lavapipe), the next
    // frame is also started before the current one is handed over, so that onFrame (holo
    // render's writes) runs while the device works on it: onFrame must not use this renderer.
    // HOLO_NEXT_FRAME_FIRST = "1" or "0" forces either order (another value: InputError naming
    // it). A frame's "total" is the time from the previous frame's hand-over to its own, less
    // the previous frame's onFrame where it ran inside that interval.
    void RenderSequence(int first, int count, bool keepFields, const std::function<void(int, FrameResult&)>& onFrame);
    void ResetAccumulation();
    int AccumulatedFrames() const { return accumulated_; }
    const WrpLayout& Layout() const { return layout_; }
    // The recording planes of this renderer's frames: empty until the first frame chose them.
    const std::optional<RecordingPlanes>& Planes() const { return planes_; }
    const RunOptions& Options() const { return options_; }

  private:
    RunOptions options_;
    PointSource source_;
    WrpLayout layout_;
    std::array<Lut, kChannels> luts_;
    std::unique_ptr<FrameBackend> backend_;  // splat, propagate, encode (render.backend)
    FrameResult RenderImpl(int frame, bool keepFields, bool accumulate);
    // A frame in two halves: up to the backend's Submit, then its Encode and the counters.
    void Start(const SplatInput& input, bool keepFields, bool accumulate, FrameResult& result);
    void Finish(bool keepFields, FrameResult& result);
    KernelStats kernel_;  // the frame in flight's (a GPU backend fills in its fragments at Encode)

    int accumulated_ = 0;  // batches in the backend's accumulation
    std::optional<RecordingPlanes> planes_;  // chosen from the first frame's points, then kept
};

// The shared propagator's counters since its last Configure (FFT plans estimated, measured or
// rebuilt from wisdom; transfer functions built, loaded from the disk cache, reused), added to
// `stats` for --stats: where a run's first frame spent its set-up.
void CountPropagatorSetup(Stats& stats);

// A source that returns the same hologram-space points every frame.
PointSource FixedPoints(HologramPoints points);

// Bytes a frame needs (WRPs, FFT plans, point buffers): refused up front when too large.
std::size_t EstimateFrameBytes(const RunOptions& options);

}  // namespace holo
