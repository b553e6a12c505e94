// From hologram-space points to SLM fields, the part of the pipeline every front end shares
// (holo field, holo render, the library API): the WRP grid, splatting onto it, and the
// propagation WRP -> SLM (DESIGN.md "Propagation").
#pragma once

#include <array>
#include <span>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/propagate/asm.h"
#include "holo/splat/pointfield.h"
#include "holo/util/aligned.h"
#include "holo/util/stats.h"

namespace holo {

struct RecordingPlanes;

// The WRP grid: the SLM grid plus a guard band of GuardBandPixels on each side, grown to an
// FFT-friendly size (2^a 3^b 5^c 7^d) whose difference to the SLM size is even, so that the
// SLM window sits centred with pixel centres that coincide exactly. Padding::Double makes the
// grid at least twice the SLM size; Padding::Linear keeps this grid and propagates on a larger
// one (PropagateWrpToSlm). One grid serves all three channels.
struct WrpLayout {
    PlaneGeometry grid;    // the whole WRP, centred on the optical axis
    int guard = 0;         // guard band of DESIGN.md, pixels (largest channel)
    int windowX = 0;       // the SLM window inside the grid
    int windowY = 0;
    int slmWidth = 0, slmHeight = 0;
};
WrpLayout ChooseWrpLayout(const RunOptions& options);

// The point-field kernel's settings for channel c under the run's options.
PointFieldSettings FieldSettings(const RunOptions& options, int channel);

// Adds the points of `channel` to `wrp` (sized as layout.grid); counts into stats.
void SplatChannel(const HologramPoints& points, int channel, const RunOptions& options, const WrpLayout& layout,
                  ComplexPlane& wrp, const uint16_t* segmentMasks = nullptr, KernelStats* kernelStats = nullptr);

// Adds every point to its channel's WRP, all three channels in one pass over the points.
void SplatFrame(const HologramPoints& points, const RunOptions& options, const WrpLayout& layout,
                std::array<ComplexPlane, kChannels>& wrps, const uint16_t* segmentMasks = nullptr,
                KernelStats* kernelStats = nullptr);

// Propagates the WRP (in place) by -z_w to the SLM plane; the SLM field is then the grid's SLM
// window (SlmWindow, or EncodePhaseWindow in place). With Padding::Linear the propagation runs on
// a larger zero-padded grid and only the SLM window is written back; the guard band is left as
// it was. planeDepth: a recording plane at z_w - planeDepth instead (RecordingPlanes).
void PropagateWrpToSlm(ComplexPlane& wrp, int channel, const RunOptions& options,
                       AsmPropagator& propagator = SharedPropagator(), double planeDepth = 0.0);

// Recording planes (hologram.wrp, recording_planes.h): every point onto its plane's WRP of its
// channel, planes[k * kChannels + c] (all sized as `grid`), in one pass over the points.
void SplatPlanes(const HologramPoints& points, const RunOptions& options, const PlaneGeometry& grid,
                 const std::vector<double>& planeDepths, std::vector<ComplexPlane>& planes,
                 const uint16_t* segmentMasks = nullptr, KernelStats* kernelStats = nullptr);

// One channel's planes (planes[k], recorded at z_w - planeDepths[k], each sized as the WRP
// layout's grid) propagated to the SLM plane and summed: one forward transform per plane, the
// products with each plane's transfer function added in the frequency domain, one inverse
// transform. The sum lands in planes[0]'s SLM window, as PropagateWrpToSlm leaves it; the other
// planes are overwritten (their spectra).
void PropagatePlanesToSlm(std::span<ComplexPlane* const> planes, const std::vector<double>& planeDepths, int channel,
                          const RunOptions& options, AsmPropagator& propagator = SharedPropagator());

// The SLM field of the points of one channel recorded on `planes` (K = 0: splatted straight
// onto the SLM grid), as holo field and the library compute it. Counts into kernelStats.
ComplexPlane ChannelSlmField(const HologramPoints& points, int channel, const RunOptions& options,
                             const RecordingPlanes& planes, KernelStats* kernelStats = nullptr,
                             AsmPropagator& propagator = SharedPropagator());

// The layout of splatting straight onto the SLM plane (hologram.wrp = 0): the SLM grid, no guard.
WrpLayout SlmOnlyLayout(const RunOptions& options);

// Propagates the WRP (in place) by -z_w to the SLM plane and returns the SLM window.
ComplexPlane WrpToSlm(ComplexPlane& wrp, int channel, const RunOptions& options, const WrpLayout& layout,
                      AsmPropagator& propagator = SharedPropagator());

// The WRP's SLM window (guard band cut off), without propagating.
ComplexPlane SlmWindow(const ComplexPlane& wrp, const WrpLayout& layout);

// Parses "r", "g", "b" (or 0, 1, 2); InputError naming `key` otherwise.
int ParseChannel(const std::string& text, const std::string& key);

}  // namespace holo
