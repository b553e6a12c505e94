// The viewer simulator (DESIGN.md "Reconstruction and metrics"): what an eye focused at
// distance z from the SLM sees of phase-only holograms. For each channel and frame the SLM
// field exp(j phi) is propagated by +z with zero padding (band-limited ASM), the SLM window is
// cropped, and its intensity |U|^2 is averaged over the frames (time multiplexing). The result
// is linear intensity per channel, in units of the SLM's incident intensity (a plane phase map
// gives 1 at z = 0).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/slm.h"
#include "holo/propagate/asm.h"
#include "holo/util/aligned.h"

namespace holo {

// Linear intensity, one plane per channel (r, g, b), each of the SLM's size.
struct RgbPlanes {
    std::array<RealPlane, kChannels> channel;
};

// Phase maps in radians (any range; decoded from 8 bits elsewhere), W x H of the SLM each:
// frames[c][f] is channel c, frame f. A channel with no frames reconstructs to zero.
using ChannelFrames = std::array<std::vector<RealPlane>, kChannels>;

// The power each channel's laser shows each frame with (DESIGN.md "Colour and amplitude"):
// power[c][f], relative to the brightest channel of the run. An empty vector for a channel
// means 1 for every frame (equal powers, the phase maps alone).
using ChannelPowers = std::array<std::vector<double>, kChannels>;

struct ReconstructOptions {
    std::vector<double> focus;  // focus distances z, metres from the SLM (the SLM field propagated by +z)
    Padding padding = Padding::Guard;
    std::optional<Pupil> pupil;  // eye position and aperture in the Fourier plane
    ChannelPowers power;         // per channel and frame; empty: equal
};

// One channel at several focus distances: the SLM field of each frame is transformed once and
// propagated to every z with one multiply and one inverse transform each. Returns one intensity
// plane (frame average) per focus distance, of the frames' size. `power` (empty, or one per
// frame) scales each frame's intensity: the laser power it is shown with; a frame of power 0
// is black and costs nothing.
std::vector<RealPlane> ReconstructChannel(std::span<const RealPlane> frames, double wavelength, double pitch,
                                          std::span<const double> focus, Padding padding, const Pupil* pupil,
                                          AsmPropagator& propagator = SharedPropagator(),
                                          std::span<const double> power = {});

// Powers from per-frame WRP energies energy[f][c]: each divided by the largest over all
// frames and channels (0 when every channel is empty).
ChannelPowers PowersFromEnergies(std::span<const std::array<double, kChannels>> energy);

// All three channels, each with its wavelength from `slm`, at every focus distance of
// `options`: result[k] is the image at options.focus[k]. Throws InputError for a phase map of
// the wrong size, a non-finite focus distance or a bad pupil.
std::vector<RgbPlanes> ReconstructFocalStack(const ChannelFrames& frames, const SlmSpec& slm,
                                             const ReconstructOptions& options,
                                             AsmPropagator& propagator = SharedPropagator());

// One focus distance.
RgbPlanes Reconstruct(const ChannelFrames& frames, const SlmSpec& slm, double focus,
                      Padding padding = Padding::Guard, const Pupil* pupil = nullptr,
                      AsmPropagator& propagator = SharedPropagator());

// ---- Scaling for display ----
//
// A reconstruction of a sparse point hologram is speckled: a few pixels are tens of times
// brighter than the image they belong to, so dividing by the maximum would leave the picture
// black. The white level is instead a high percentile (default 99.5 %) of the per-pixel maximum
// over the three channels: one scale for all channels keeps the colour balance, the per-pixel
// maximum keeps a pixel that is bright in one channel only from counting as dark, and the
// brightest 0.5 % of the pixels clip to 1.

// The intensity that ScaleForDisplay maps to 1 (0 for an all-black image): the `percentile`
// of the per-pixel maximum over the channels, exact (a parallel radix selection). Channels may
// be empty; the others must have one size.
float DisplayWhiteLevel(const std::array<RealPlane, kChannels>& channels, double percentile = 99.5);
float DisplayWhiteLevel(const RgbPlanes& image, double percentile = 99.5);

// image / DisplayWhiteLevel, clamped to [0, 1], still linear (sRGB encoding is the writer's).
RgbPlanes ScaleForDisplay(const RgbPlanes& image, double percentile = 99.5);

}  // namespace holo
