// `holo reconstruct DIR --focus Z[,Z...] [--pupil X,Y,R] --out FILE.png [--linear FILE.npy|.exr]`:
// what a viewer focused at distance Z (metres from the SLM, "mm" suffix accepted) sees of the
// phase maps in DIR (written by `holo render`), averaged over the time-multiplexed frames.
#include <charconv>
#include <filesystem>
#include <memory>

#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/encode/lut.h"
#include "holo/encode/phase.h"
#include "holo/io/exr.h"
#include "holo/io/file.h"
#include "holo/io/npy.h"
#include "holo/io/output_dir.h"
#include "holo/io/phase_maps.h"
#include "holo/io/png.h"
#include "holo/pipeline/hologram_files.h"
#include "holo/pipeline/sources.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/util/config.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"
#include "holo/util/progress.h"

namespace holo::cli {

namespace fs = std::filesystem;

namespace {

struct ReconstructArgs {
    CommonArgs common;
    std::string directory;
    std::string focus;
    std::string pupil;
    std::string out;
    std::string linear;
    int frames = 0;  // 0: all
};

double ParseLength(const std::string& text, const std::string& key) {
    std::string number = text;
    double unit = 1.0;
    if (number.size() > 2 && number.substr(number.size() - 2) == "mm") {
        number.resize(number.size() - 2);
        unit = 1e-3;
    }
    try {
        size_t used = 0;
        double value = std::stod(number, &used);
        if (used != number.size() || !std::isfinite(value)) throw std::invalid_argument(text);
        return value * unit;
    } catch (const std::exception&) {
        ThrowInput("{} {}: expected a distance in metres (or with mm)", key, text);
    }
}

std::vector<std::string> SplitCommas(const std::string& text) {
    std::vector<std::string> parts;
    for (std::string_view part : Split(text, ',')) parts.emplace_back(part);
    return parts;
}

std::string FocusOutputPath(const std::string& out, double focus, size_t count) {
    if (count == 1) return out;
    fs::path path(out);
    return (path.parent_path() / fmt::format("{}_z{:.3f}mm{}", path.stem().string(), focus * 1e3,
                                             path.extension().string()))
        .string();
}

void RunReconstruct(const ReconstructArgs& args) {
    // The run's own configuration when the directory has one, then CONFIG and --set.
    CommonArgs common = args.common;
    std::vector<std::string> shortcuts;
    std::string saved = (fs::path(args.directory) / "holo.toml").string();
    if (common.configPath.empty() && fs::exists(saved)) common.configPath = saved;
    RunOptions options = LoadRunOptions(common, shortcuts);
    ThreadLimit threads(options.render.threads);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));

    std::string extension = fs::path(args.out).extension().string();
    if (extension != ".png") ThrowInput("--out {}: expected a .png file", args.out);
    if (!args.linear.empty()) {
        std::string ext = fs::path(args.linear).extension().string();
        if (ext != ".npy" && ext != ".exr") ThrowInput("--linear {}: expected a .npy or .exr file", args.linear);
    }
    // Both outputs are checked before anything is computed or written (a folder that is missing,
    // a path that is a folder), and every file goes through a staging folder beside it, moved
    // into place only when all are written: a failure leaves no --out file without its --linear.
    for (auto [flag, path] : {std::pair{"--out", &args.out}, std::pair{"--linear", &args.linear}}) {
        if (path->empty()) continue;
        fs::path parent = fs::path(*path).parent_path();
        if (!parent.empty() && !fs::is_directory(parent)) ThrowInput("{} {}: no such directory", flag, *path);
        if (fs::is_directory(*path)) ThrowInput("{} {}: is a directory", flag, *path);
    }
    if (!args.linear.empty() && fs::weakly_canonical(args.linear) == fs::weakly_canonical(args.out))
        ThrowInput("--linear {}: the same file as --out", args.linear);
    ReconstructOptions reconstruct;
    reconstruct.padding = options.propagate.padding;
    for (const std::string& z : SplitCommas(args.focus)) reconstruct.focus.push_back(ParseLength(z, "--focus"));
    if (!args.pupil.empty()) {
        auto parts = SplitCommas(args.pupil);
        if (parts.size() != 3) ThrowInput("--pupil {}: expected X,Y,R (fractions of the band, 1 = full)", args.pupil);
        double v[3];
        for (int i = 0; i < 3; ++i) {
            try {
                size_t used = 0;
                v[i] = std::stod(parts[i], &used);
                if (used != parts[i].size() || !std::isfinite(v[i])) throw std::invalid_argument(parts[i]);
            } catch (const std::exception&) {
                ThrowInput("--pupil {}: '{}' is not a number", args.pupil, parts[i]);
            }
        }
        if (!(v[2] > 0.0)) ThrowInput("--pupil {}: radius must be positive", args.pupil);
        reconstruct.pupil = Pupil{v[0], v[1], v[2]};
    }

    auto paths = FindPhaseMaps(args.directory);
    {
        std::size_t frameCount = 0;
        for (const auto& channel : paths)
            frameCount += args.frames > 0 ? std::min<size_t>(channel.size(), size_t(args.frames)) : channel.size();
        CheckMemoryNeed(EstimateReconstructBytes(options, frameCount, reconstruct.focus.size()),
                        fmt::format("{}: {} phase maps of {} x {} (slm.width x slm.height), {} --focus plane(s)",
                                    args.directory, frameCount, options.slm.width, options.slm.height,
                                    reconstruct.focus.size()));
    }
    ChannelFrames frames;
    for (int c = 0; c < kChannels; ++c) {
        Lut lut = Lut::Load(options.encode.lutFiles[c]);
        size_t count = paths[c].size();
        if (args.frames > 0) count = std::min<size_t>(count, size_t(args.frames));
        for (size_t f = 0; f < count; ++f) {
            Image image = ReadPng(paths[c][f]);
            if (image.channels != 1 || image.bitDepth != 8)
                ThrowInput("{}: expected an 8-bit grey phase map", paths[c][f]);
            if (image.width != options.slm.width || image.height != options.slm.height)
                ThrowInput("{}: {} x {} pixels, the SLM has {} x {}", paths[c][f], image.width, image.height,
                           options.slm.width, options.slm.height);
            frames[c].push_back(DecodePhase(image.data8, image.width, image.height, lut));
        }
    }
    // DESIGN.md "Colour and amplitude": each channel at the laser power its set asks for.
    if (options.reconstruct.channelPower == ChannelPower::Hologram) {
        const fs::path powerFile = fs::path(args.directory) / "channel_power.json";
        if (!fs::exists(powerFile))
            ThrowInput("{}: missing (hologram sets from before holo wrote channel powers need "
                       "--set reconstruct.channel_power=equal)",
                       powerFile.string());
        std::size_t most = 0;
        for (int c = 0; c < kChannels; ++c) most = std::max(most, frames[c].size());
        ChannelPowers power = ReadChannelPowers(powerFile.string(), most);
        for (int c = 0; c < kChannels; ++c) power[c].resize(frames[c].size());
        reconstruct.power = std::move(power);
    }
    std::vector<RgbPlanes> images = ReconstructFocalStack(frames, options.slm, reconstruct);
    auto folderOf = [](const std::string& path) {
        fs::path parent = fs::path(path).parent_path();
        return parent.empty() ? std::string(".") : parent.string();
    };
    StagedDirectory outDir(folderOf(args.out), false);
    std::unique_ptr<StagedDirectory> linearDir;  // only when --linear goes to another folder
    if (!args.linear.empty() && fs::weakly_canonical(folderOf(args.linear)) != fs::weakly_canonical(outDir.Directory()))
        linearDir = std::make_unique<StagedDirectory>(folderOf(args.linear), false);
    std::vector<std::string> written;
    for (size_t k = 0; k < images.size(); ++k) {
        RgbPlanes display = ScaleForDisplay(images[k]);
        std::string path = FocusOutputPath(args.out, reconstruct.focus[k], images.size());
        PngWriteOptions png;
        png.srgbChunk = true;
        WritePng(outDir.File(fs::path(path).filename().string()), ImageFromPlanes(display.channel, 8, Transfer::Srgb),
                 png);
        written.push_back(path);
        if (!args.linear.empty()) {
            std::string linearPath = FocusOutputPath(args.linear, reconstruct.focus[k], images.size());
            StagedDirectory& dir = linearDir ? *linearDir : outDir;
            std::string staged = dir.File(fs::path(linearPath).filename().string());
            if (fs::path(linearPath).extension() == ".npy") WriteNpyPlanes(staged, images[k].channel);
            else WriteExrRgb(staged, images[k].channel[0], images[k].channel[1], images[k].channel[2]);
            written.push_back(linearPath);
        }
    }
    outDir.Commit();
    if (linearDir) linearDir->Commit();
    for (const std::string& path : written) fmt::print("{}\n", path);
}

}  // namespace

void AddReconstructCommand(CLI::App& app) {
    auto* command = app.add_subcommand("reconstruct", "simulate what a viewer focused at Z sees of rendered phase maps");
    static ReconstructArgs args;
    command->add_option("directory", args.directory, "directory written by holo render")->required();
    AddCommonOptions(command, args.common, false);
    command->add_option("--config", args.common.configPath, "TOML configuration (default: DIR/holo.toml)");
    command->add_option("--focus", args.focus, "focus distance(s) from the SLM in metres, e.g. 0.006,8mm")->required();
    command->add_option("--pupil", args.pupil, "eye pupil X,Y,R in the Fourier plane, in units of 1/(2p)");
    command->add_option("--out", args.out, "sRGB PNG (one per focus: _z<mm>mm suffix when several)")->required();
    command->add_option("--linear", args.linear, "also write linear intensity as .npy (H x W x 3) or .exr");
    command->add_option("--frames", args.frames, "use the first N frames (default all)")->check(CLI::NonNegativeNumber);
    command->callback([] { RunReconstruct(args); });
}

}  // namespace holo::cli
