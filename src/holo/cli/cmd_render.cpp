// `holo render [CONFIG] [--scene FILE] [--points N] [--frames N] [--seed S] [--scatter M]
//  [--radius-scale R] [--set key=value]... --out DIR [--save-field] [--stats]`
// writes DIR/phase_{r,g,b}_NNN.png, DIR/phase_rgb_NNN.png, DIR/channel_power.json,
// DIR/timings.json, DIR/holo.toml and, with --save-field, DIR/field_{r,g,b}_NNN.npy (DESIGN.md
// "Command-line contract").
// `--input FILE.ply|builtin` renders a hologram-space point cloud instead of a scene.
#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/pipeline/sources.h"
#include "holo/io/output_dir.h"
#include "holo/pipeline/hologram_files.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/pipeline/render.h"
#include "holo/util/parallel.h"
#include "holo/util/progress.h"
#include "holo/util/timing.h"

namespace holo::cli {

namespace {

struct RenderArgs {
    SourceArgs source;
    std::string out;
    bool saveField = false;
};

void RunRender(const RenderArgs& args) {
    RunOptions options = LoadSourceOptions(args.source);
    ThreadLimit threads(options.render.threads);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));
    CheckMemory(options);

    // Everything that can fail on input is checked before the first file is written.
    PointSource source = MakePointSource(options, args.source.input);
    FrameRenderer renderer(options, std::move(source));
    StagedDirectory out(args.out);

    const int width = options.slm.width, height = options.slm.height;
    Stats all;
    std::vector<Stats> perFrame;
    std::vector<std::array<double, kChannels>> energy;
    ProgressBar progress("render", options.render.frames);
    // Pipelined: frame f + 1's rays run on the host while the backend finishes frame f.
    renderer.RenderSequence(0, options.render.frames, args.saveField, [&](int f, FrameResult& result) {
        {
            ScopedTimer timer(&result.stats, "write");
            WritePhaseFrame(out, f, result.levels, width, height, args.saveField ? &result.fields : nullptr);
        }
        perFrame.push_back(result.stats);
        energy.push_back(result.energy);
        all.Merge(result.stats);
        progress.Advance();
    });
    progress.Done();
    // holo.toml names the recording planes the first frame chose, so that it repeats the bytes.
    const RunOptions saved = renderer.Planes() ? WithPlanes(options, *renderer.Planes()) : options;
    WriteRunFiles(out, TimingsJson(perFrame, options.render.frames), saved, energy);
    out.Commit();
    if (args.source.common.stats) {
        CountPropagatorSetup(all);
        fmt::print(stderr, "{}", all.Table());
    }
    fmt::print("{}: {} frame(s), {} x {} phase maps per channel\n", args.out, options.render.frames, width, height);
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
    auto* command = app.add_subcommand("render", "render phase holograms of a scene (or a hologram-space point cloud)");
    static RenderArgs args;
    AddSourceOptions(command, args.source);
    command->add_option("--out", args.out, "output directory")->required();
    command->add_flag("--save-field", args.saveField, "also write the complex SLM fields as .npy");
    command->callback([] { RunRender(args); });
}

}  // namespace holo::cli
