#include "holo/batch/item.h"

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <fmt/format.h>

#include "holo/batch/sha256.h"
#include "holo/encode/lut.h"
#include "holo/encode/phase.h"
#include "holo/eval/reference.h"
#include "holo/io/cleanup.h"
#include "holo/io/exr.h"
#include "holo/io/file.h"
#include "holo/io/npy.h"
#include "holo/io/output_dir.h"
#include "holo/io/png.h"
#include "holo/pipeline/hologram_files.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/project/pipeline.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/scene/load.h"
#include "holo/util/error.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kStagingMark = ".partial-";

double MsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

Json Vec3Json(Vec3 v) {
    Json a = Json::MakeArray();
    a.Push(v.x), a.Push(v.y), a.Push(v.z);
    return a;
}

// The hidden folder an item is written into: ".NAME.partial-HOST-PID", unique to this process
// on a cluster's shared file system.
std::string StagingFolder(const std::string& outDir, const BatchItem& item) {
    char host[256] = "host";
    ::gethostname(host, sizeof host - 1);
    return (fs::path(outDir) / fmt::format(".{}{}{}-{}", item.name, kStagingMark, host, long(::getpid()))).string();
}

// Reconstructions at the job's focus distances, from the phase levels as written (8 bits
// through the LUT), each channel at its frame's laser power (DESIGN.md "Colour and amplitude").
void WriteReconstructions(StagedDirectory& out, const BatchOutputs& outputs, const RunOptions& options,
                          const std::vector<std::array<std::vector<uint8_t>, kChannels>>& levels,
                          const std::vector<std::array<double, kChannels>>& energy) {
    ChannelFrames frames;
    for (int c = 0; c < kChannels; ++c) {
        const Lut lut = Lut::Load(options.encode.lutFiles[c]);
        for (const auto& frame : levels) frames[c].push_back(DecodePhase(frame[c], options.slm.width, options.slm.height, lut));
    }
    ReconstructOptions reconstruct;
    reconstruct.focus = outputs.focus;
    reconstruct.padding = options.propagate.padding;
    if (options.reconstruct.channelPower == ChannelPower::Hologram) reconstruct.power = PowersFromEnergies(energy);
    const std::vector<RgbPlanes> images = ReconstructFocalStack(frames, options.slm, reconstruct);
    for (std::size_t k = 0; k < images.size(); ++k) {
        const std::string stem = fmt::format("reconstruction_z{:.3f}mm", outputs.focus[k] * 1e3);
        if (outputs.reconstructionPng) {
            PngWriteOptions png;
            png.srgbChunk = true;
            WritePng(out.File(stem + ".png"), ImageFromPlanes(ScaleForDisplay(images[k]).channel, 8, Transfer::Srgb), png);
        }
        const auto& ch = images[k].channel;
        if (outputs.reconstructionExr) WriteExrRgb(out.File(stem + ".exr"), ch[0], ch[1], ch[2]);
        if (outputs.reconstructionNpy) WriteNpyPlanes(out.File(stem + ".npy"), ch);
    }
}

// The pinhole render of the item's view (linear RGB, the reference's scale) and its view-space
// depth (0 where the ray missed).
void WritePinhole(StagedDirectory& out, const BatchOutputs& outputs, const PointPipeline& pipeline,
                  const RunOptions& options) {
    const PinholeReference reference = RenderPinholeReference(pipeline, options);
    const auto& rgb = reference.front.radiance.channel;
    const RealPlane& depth = reference.front.viewDepth;
    if (outputs.pinholeExr) {
        WriteExrRgb(out.File("pinhole_rgb.exr"), rgb[0], rgb[1], rgb[2]);
        const ExrChannel z[] = {{"Z", &depth}};
        WriteExr(out.File("pinhole_depth.exr"), z);
    }
    if (outputs.pinholeNpy) {
        WriteNpyPlanes(out.File("pinhole_rgb.npy"), rgb);
        WriteNpy(out.File("pinhole_depth.npy"), depth);
    }
}

void WriteItemFiles(StagedDirectory& out, const BatchJob& job, const BatchItem& item, ItemTimings& timings) {
    const RunOptions& options = item.options;
    const BatchOutputs& outputs = job.outputs;
    auto start = std::chrono::steady_clock::now();
    LoadOptions load;
    load.printWarnings = false;
    load.animation = item.animation;
    load.animationTime = item.time;
    auto pipeline = std::make_shared<const PointPipeline>(LoadSceneFor(options.scene, load), options, load);
    FrameRenderer renderer(options, ScenePointSource(pipeline));
    const int width = options.slm.width, height = options.slm.height;
    std::vector<std::array<double, kChannels>> energy;
    std::vector<std::array<std::vector<uint8_t>, kChannels>> levels;
    double writeMs = 0;
    renderer.RenderSequence(0, options.render.frames, outputs.fields, [&](int f, FrameResult& result) {
        auto written = std::chrono::steady_clock::now();
        WritePhaseFrame(out, f, result.levels, width, height, outputs.fields ? &result.fields : nullptr,
                        PhaseFileSet{outputs.phase, outputs.packedRgb});
        writeMs += MsSince(written);
        energy.push_back(result.energy);
        if (!outputs.focus.empty()) levels.push_back(std::move(result.levels));
    });
    auto written = std::chrono::steady_clock::now();
    if (outputs.channelPower)
        WriteFileAtomically(out.File("channel_power.json"),
                            [&](AtomicFile& file) { file.Write(ChannelPowerJson(energy).Dump() + "\n"); });
    if (outputs.config)
        WriteFileAtomically(out.File("holo.toml"), [&](AtomicFile& file) { file.Write(ToToml(options)); });
    writeMs += MsSince(written);
    if (!outputs.focus.empty()) WriteReconstructions(out, outputs, options, levels, energy);
    if (outputs.pinholeExr || outputs.pinholeNpy) WritePinhole(out, outputs, *pipeline, options);
    timings.writeMs = writeMs;
    timings.renderMs = MsSince(start) - writeMs;
}

// Every file of the finished folder with its size and SHA-256, hashed in parallel.
std::vector<ItemFile> HashFolder(const std::string& folder) {
    std::vector<ItemFile> files;
    for (const auto& entry : fs::directory_iterator(folder))
        if (entry.is_regular_file()) files.push_back({entry.path().filename().string(), uint64_t(entry.file_size()), ""});
    std::sort(files.begin(), files.end(), [](const ItemFile& a, const ItemFile& b) { return a.name < b.name; });
    tbb::parallel_for(std::size_t(0), files.size(), [&](std::size_t i) {
        files[i].sha256 = Sha256File((fs::path(folder) / files[i].name).string());
    });
    return files;
}

}  // namespace

std::string ItemFolder(const std::string& outDir, const BatchItem& item) { return (fs::path(outDir) / item.name).string(); }

ItemRecord RenderBatchItem(const BatchJob& job, const BatchItem& item, const std::string& outDir) {
    const auto start = std::chrono::steady_clock::now();
    ItemRecord record;
    const std::string staging = StagingFolder(outDir, item);
    const std::string folder = ItemFolder(outDir, item);
    {
        // The item's files, written through a staged directory inside the hidden folder.
        StagedDirectory out(staging);
        WriteItemFiles(out, job, item, record.timings);
        RegisterPartial(staging, PartialKind::Staging);
        out.Commit();
    }
    try {
        std::error_code ec;
        fs::remove_all(folder, ec);  // an earlier, incomplete or outdated, render of the item
        fs::rename(staging, folder);
    } catch (const fs::filesystem_error& e) {
        std::error_code ec;
        fs::remove_all(staging, ec);
        UnregisterPartial(staging);
        ThrowInput("{}: cannot move the item into place ({})", folder, e.code().message());
    }
    UnregisterPartial(staging);
    const auto hashed = std::chrono::steady_clock::now();
    record.files = HashFolder(folder);
    record.timings.hashMs = MsSince(hashed);
    record.timings.totalMs = MsSince(start);
    return record;
}

void RemoveStaleItemStaging(const std::string& outDir) {
    std::error_code ec;
    for (fs::directory_iterator it(outDir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.size() > 1 && name[0] == '.' && name.find(kStagingMark) != std::string::npos) {
            std::error_code removeError;
            fs::remove_all(it->path(), removeError);
        }
    }
}

Json ItemInputs(const BatchJob& job, const BatchItem& item) {
    Json inputs = Json::MakeObject();
    inputs["scene"] = item.scene;
    inputs["scene_file"] = item.options.scene.file.empty() ? std::string("demo") : item.options.scene.file;
    inputs["view"] = item.view;
    if (item.camera) {
        Json camera = Json::MakeObject();
        camera["position"] = Vec3Json(item.camera->position);
        camera["target"] = Vec3Json(item.camera->target);
        camera["up"] = Vec3Json(item.camera->up);
        camera["fov_y"] = item.options.scene.fovY;
        inputs["camera"] = camera;
    }
    if (item.animation >= 0) {
        inputs["animation"] = item.animation;
        inputs["time"] = item.time;
    }
    inputs["seed"] = item.options.render.seed;
    inputs["subframes"] = item.options.render.frames;
    inputs["points"] = item.options.render.points;
    inputs["slm"] = fmt::format("{} x {}", item.options.slm.width, item.options.slm.height);
    // Any other change of the configuration: a digest of the resolved options.
    const std::string toml = ToToml(item.options);
    inputs["config_sha256"] = Sha256Hex({reinterpret_cast<const uint8_t*>(toml.data()), toml.size()});
    const BatchOutputs& o = job.outputs;
    Json outputs = Json::MakeObject();
    outputs["phase"] = o.phase, outputs["packed_rgb"] = o.packedRgb, outputs["channel_power"] = o.channelPower;
    outputs["fields"] = o.fields, outputs["config"] = o.config;
    outputs["pinhole"] = fmt::format("{}{}", o.pinholeExr ? "exr " : "", o.pinholeNpy ? "npy" : "");
    Json focus = Json::MakeArray();
    for (double z : o.focus) focus.Push(z);
    outputs["focus"] = focus;
    outputs["reconstruction"] = fmt::format("{}{}{}", o.reconstructionPng ? "png " : "", o.reconstructionExr ? "exr " : "",
                                            o.reconstructionNpy ? "npy" : "");
    inputs["outputs"] = outputs;
    return inputs;
}

}  // namespace holo
