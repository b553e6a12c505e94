#include "holo/pipeline/hologram_files.h"

#include <tbb/parallel_for.h>

#include <fmt/core.h>

#include <cmath>

#include "holo/io/file.h"
#include "holo/io/npy.h"
#include "holo/io/png.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"
#include "holo/util/timing.h"

namespace holo {

std::string FrameFileName(const std::string& prefix, int channel, int frame, const std::string& extension) {
    return channel >= 0 ? fmt::format("{}_{}_{:03d}.{}", prefix, ChannelName(channel), frame, extension)
                        : fmt::format("{}_{:03d}.{}", prefix, frame, extension);
}

void WritePhaseFrame(StagedDirectory& out, int frame, const std::array<std::vector<uint8_t>, kChannels>& levels,
                     int width, int height, const std::array<ComplexPlane, kChannels>* fields, PhaseFileSet set) {
    PngWriteOptions png;
    png.adaptiveFilter = false;  // phase maps are noise-like: filters cost time, gain nothing
    png.compressionLevel = 1;
    png.runsOnly = true;  // their one redundancy: runs of a zero field's level
    // StagedDirectory::File remembers each name: ask for them all before the parallel writes.
    std::array<std::string, kChannels + 1> names;
    std::array<std::string, kChannels> fieldNames;
    for (int c = 0; c < kChannels; ++c) {
        if (set.perChannel) names[c] = out.File(FrameFileName("phase", c, frame, "png"));
        if (fields) fieldNames[c] = out.File(FrameFileName("field", c, frame, "npy"));
    }
    if (set.packed) names[kChannels] = out.File(FrameFileName("phase_rgb", -1, frame, "png"));
    tbb::parallel_for(0, kChannels + 1, [&](int c) {
        if (c == kChannels) {
            if (set.packed) WritePng(names[c], PlanarImage8{width, height, {levels[0], levels[1], levels[2]}}, png);
            return;
        }
        if (set.perChannel) WritePng(names[c], PlanarImage8{width, height, {levels[c]}}, png);
        if (fields) WriteNpy(fieldNames[c], (*fields)[c]);
    });
}

Json TimingsJson(const std::vector<Stats>& perFrame, int framesRendered) {
    Json timings = Json::MakeObject();
    Json median = Json::MakeObject();
    for (const char* stage :
         {"scatter", "shade", "project", "occlusion", "plan", "splat", "propagate", "encode", "total", "write"}) {
        std::vector<double> values;
        for (const Stats& s : perFrame) values.push_back(s.milliseconds.count(stage) ? s.milliseconds.at(stage) : 0.0);
        median[stage] = values.empty() ? 0.0 : Median(values);
    }
    // A GPU backend's device time per stage (docs/gpu.md), beside the host's wall times.
    for (const char* stage : {"gpu_scatter", "gpu_shade", "gpu_project", "gpu_occlusion", "gpu_prepare", "gpu_splat",
                              "gpu_propagate", "gpu_encode", "gpu_total"}) {
        std::vector<double> values;
        for (const Stats& s : perFrame)
            if (s.milliseconds.count(stage)) values.push_back(s.milliseconds.at(stage));
        if (!values.empty()) median[stage] = Median(values);
    }
    timings["milliseconds"] = median;
    Stats all;
    Json frames = Json::MakeArray();
    for (const Stats& s : perFrame) {
        all.Merge(s);
        Json frame = Json::MakeObject();
        for (auto& [stage, ms] : s.milliseconds) frame[stage] = ms;
        frames.Push(frame);
    }
    Json totals = Json::MakeObject();
    for (auto& [stage, ms] : all.milliseconds) totals[stage] = ms;
    timings["milliseconds_all_frames"] = totals;
    Json counters = Json::MakeObject();
    for (auto& [name, count] : all.counters) counters[name] = count;
    timings["counters"] = counters;
    timings["frames"] = frames;
    timings["frames_rendered"] = int64_t(framesRendered);
    timings["backend"] = all.labels.count("device") ? "vulkan" : "cpu";
    if (all.labels.count("device")) timings["device"] = all.labels.at("device");
    // Where the shading's and the occlusion's rays ran (render.rays): "cpu" or the GPU's name.
    if (all.labels.count("rays_device")) timings["rays_device"] = all.labels.at("rays_device");
    // Where each stage ran: "cpu" or the Vulkan device's name (the splat, propagation and
    // encoding with render.backend = "vulkan"; the point stages' rays with render.rays; the
    // Vulkan splat's preparation and binning, splat_prepare: docs/gpu.md).
    Json devices = Json::MakeObject();
    const std::string backend = all.labels.count("device") ? all.labels.at("device") : "cpu";
    for (const char* stage : {"scatter", "shade", "project", "occlusion", "splat_prepare"})
        if (auto it = all.labels.find(std::string("device_") + stage); it != all.labels.end()) devices[stage] = it->second;
    for (const char* stage : {"splat", "propagate", "encode"})
        if (all.milliseconds.count(stage)) devices[stage] = backend;
    timings["stage_devices"] = devices;
    // hologram.wrp's layout (recording_planes.h), chosen at the first frame.
    if (all.labels.count("recording_planes")) timings["recording_planes"] = all.labels.at("recording_planes");
    MachineInfo machine = DescribeMachine();
    timings["machine"]["cpu"] = machine.cpu;
    timings["machine"]["threads"] = ThreadLimit::Current();
    return timings;
}

Json ChannelPowerJson(const std::vector<std::array<double, kChannels>>& energy) {
    const ChannelPowers power = PowersFromEnergies(energy);
    Json doc = Json::MakeObject();
    doc["format"] = "holo channel power";
    doc["version"] = 1;
    doc["description"] =
        "laser power per frame and channel (r, g, b), relative to the brightest channel of the run; "
        "wrp_energy is the energy each channel's recording plane received";
    Json powers = Json::MakeArray(), energies = Json::MakeArray();
    for (std::size_t f = 0; f < energy.size(); ++f) {
        Json p = Json::MakeArray(), e = Json::MakeArray();
        for (int c = 0; c < kChannels; ++c) p.Push(power[c][f]), e.Push(energy[f][c]);
        powers.Push(p);
        energies.Push(e);
    }
    doc["power"] = powers;
    doc["wrp_energy"] = energies;
    return doc;
}

ChannelPowers ReadChannelPowers(const std::string& path, std::size_t frames, bool all) {
    const std::vector<uint8_t> bytes = ReadFileBytes(path, std::size_t(1) << 26);
    const Json doc = Json::Parse(std::string(bytes.begin(), bytes.end()), path);
    const Json* format = doc.Find("format");
    if (!format || !format->IsString() || format->AsString() != "holo channel power")
        ThrowInput("{}: not a holo channel power file (no \"format\": \"holo channel power\")", path);
    const Json* power = doc.Find("power");
    if (!power || !power->IsArray()) ThrowInput("{}: \"power\" must be an array of [r, g, b] per frame", path);
    const Json::Array& rows = power->Items();
    if (all) frames = rows.size();
    if (rows.size() < frames) ThrowInput("{}: {} frame(s) of channel power, the phase maps have {}", path, rows.size(), frames);
    ChannelPowers out;
    for (std::size_t f = 0; f < frames; ++f) {
        if (!rows[f].IsArray() || rows[f].Items().size() != std::size_t(kChannels))
            ThrowInput("{}: power[{}] must be [r, g, b]", path, f);
        for (int c = 0; c < kChannels; ++c) {
            const Json& v = rows[f].Items()[std::size_t(c)];
            const double p = v.IsNumber() ? v.AsDouble() : -1.0;
            if (!(p >= 0.0) || !std::isfinite(p))
                ThrowInput("{}: power[{}][{}] must be a number, zero or positive", path, f, c);
            out[c].push_back(p);
        }
    }
    return out;
}

std::string FormatChannelPowers(const ChannelPowers& power) {
    std::string text = "laser power r g b per frame (relative to the brightest):";
    for (std::size_t f = 0; f < power[0].size(); ++f)
        text += fmt::format("{} {}: {:.3f} {:.3f} {:.3f}", f ? ";" : "", f, power[0][f], power[1][f], power[2][f]);
    return text;
}

void WriteRunFiles(StagedDirectory& out, const Json& timings, const RunOptions& options,
                   const std::vector<std::array<double, kChannels>>& energy) {
    WriteFileAtomically(out.File("timings.json"), [&](AtomicFile& file) { file.Write(timings.Dump() + "\n"); });
    WriteFileAtomically(out.File("channel_power.json"),
                        [&](AtomicFile& file) { file.Write(ChannelPowerJson(energy).Dump() + "\n"); });
    WriteFileAtomically(out.File("holo.toml"), [&](AtomicFile& file) { file.Write(ToToml(options)); });
}

}  // namespace holo
