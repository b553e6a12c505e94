// The files of a hologram set, as `holo render` writes them and the viewer saves them
// (DESIGN.md "Command-line contract"): phase_{r,g,b}_NNN.png (8-bit phase per channel and
// frame), phase_rgb_NNN.png (the three packed), field_{r,g,b}_NNN.npy (complex SLM fields, on
// request), channel_power.json (the colour balance, DESIGN.md "Colour and amplitude"),
// timings.json and holo.toml. One writer, so that the two cannot drift apart.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/slm.h"
#include "holo/io/output_dir.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/util/aligned.h"
#include "holo/util/json.h"
#include "holo/util/stats.h"

namespace holo {

// "phase_g_007.png" for (prefix "phase", channel 1, frame 7, "png"); channel < 0 leaves the
// channel out ("phase_rgb_007.png" is prefix "phase_rgb", channel -1).
std::string FrameFileName(const std::string& prefix, int channel, int frame, const std::string& extension);

// Which of a frame's phase files to write (the batch renderer lets a job leave some out).
struct PhaseFileSet {
    bool perChannel = true;  // phase_{r,g,b}_NNN.png
    bool packed = true;      // phase_rgb_NNN.png
};

// Writes frame f's phase PNGs (three channels and the packed RGB) and, when `fields` is given,
// its three SLM fields as .npy, into `out`, the files compressed in parallel.
void WritePhaseFrame(StagedDirectory& out, int frame, const std::array<std::vector<uint8_t>, kChannels>& levels,
                     int width, int height, const std::array<ComplexPlane, kChannels>* fields = nullptr,
                     PhaseFileSet set = {});

// timings.json's document: "milliseconds" (per stage, the median over the frames; "total" is
// a frame's time without writing files), "milliseconds_all_frames" and "counters" (summed),
// "frames" (every frame's stages), "frames_rendered", "machine" (cpu, threads).
Json TimingsJson(const std::vector<Stats>& perFrame, int framesRendered);

// channel_power.json's document (docs/formats.md): per frame f and channel c the power
// energy[f][c] / max over the run, the raw WRP energies beside them.
Json ChannelPowerJson(const std::vector<std::array<double, kChannels>>& energy);

// Reads channel_power.json (`path`) back: power[c][f] for frames 0..frames-1 (`all`: every
// frame the file has). Throws InputError naming the file when it is malformed or holds fewer
// frames.
ChannelPowers ReadChannelPowers(const std::string& path, std::size_t frames, bool all = false);

// "laser power r g b per frame (relative to the brightest): 0: 1.000 0.412 0.087; 1: ..." for
// the operator of a colour-field-sequential display (holo slm).
std::string FormatChannelPowers(const ChannelPowers& power);

// Writes timings.json, channel_power.json (from each frame's WRP energies) and holo.toml
// (`options` resolved, as they were rendered) into `out`.
void WriteRunFiles(StagedDirectory& out, const Json& timings, const RunOptions& options,
                   const std::vector<std::array<double, kChannels>>& energy);

}  // namespace holo
