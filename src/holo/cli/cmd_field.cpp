// `holo field [CONFIG] --points FILE.ply --out FILE.npy [--channel r|g|b] [--no-propagate]`:
// the complex SLM-plane field of a point cloud given in hologram space (DESIGN.md), or with
// --no-propagate the WRP on the SLM's window. No occlusion.
#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/core/builtin_points.h"
#include "holo/io/hologram_ply.h"
#include "holo/io/npy.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace {

// --stats: the stage times and the splat's counters.
void PrintStats(Stats& stats, const KernelStats& kernel, const RecordingPlanes& planes) {
    stats.Count("points", int64_t(kernel.points));
    stats.Count("fragments", int64_t(kernel.fragments));
    stats.Count("recording_planes", planes.Count());
    CountPropagatorSetup(stats);
    fmt::print(stderr, "{}", stats.Table());
}

struct FieldArgs {
    CommonArgs common;
    std::string pointsPath;
    std::string outPath;
    std::string channel = "g";
    bool noPropagate = false;
};

void RunField(const FieldArgs& args) {
    RunOptions options = LoadRunOptions(args.common);
    ThreadLimit threads(options.render.threads);
    int channel = ParseChannel(args.channel, "--channel");
    if (args.outPath.size() < 4 || args.outPath.substr(args.outPath.size() - 4) != ".npy")
        ThrowInput("--out {}: expected a .npy file", args.outPath);
    {
        WrpLayout grid = ChooseWrpLayout(options);
        double bytes = EstimateFieldBytes(options) + (args.pointsPath == "builtin" ? EstimatePointBytes(options) : 0.0);
        CheckMemoryNeed(bytes, fmt::format("slm.width x slm.height = {} x {} with hologram.wrp_distance = {} (a {} x {} "
                                           "WRP grid)",
                                           options.slm.width, options.slm.height, options.hologram.wrpDistance,
                                           grid.grid.width, grid.grid.height));
    }
    HologramPoints points = args.pointsPath == "builtin" ? BuiltinPoints(options, options.render.seed)
                                                         : ReadHologramPly(args.pointsPath, options.hologram.wrpDistance);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));
    WrpLayout layout = ChooseWrpLayout(options);
    if (options.render.backend != RenderBackend::Cpu) {
        // Through the frame backend: every point goes to its own channel's plane, so the
        // chosen channel's plane holds exactly the CPU path's points.
        const std::array<Lut, kChannels> luts{Lut::Load(options.encode.lutFiles[0]), Lut::Load(options.encode.lutFiles[1]),
                                              Lut::Load(options.encode.lutFiles[2])};
        std::unique_ptr<FrameBackend> backend = MakeFrameBackend(options, layout, luts);
        KernelStats kernel;
        Stats stats;
        std::array<std::vector<uint8_t>, kChannels> levels;
        std::array<ComplexPlane, kChannels> fields;
        RecordingPlanes planes = PaperPlanes();  // --no-propagate: the paper's plane, as below
        if (!args.noPropagate) {
            ScopedTimer timer(&stats, "plan");
            planes = ChooseRecordingPlanes(options, points, DefaultFrameCosts(options));
            backend->UsePlanes(planes);
        }
        {
            ScopedTimer timer(&stats, "splat");
            backend->Splat(points, nullptr, kernel);
        }
        if (!args.noPropagate) {
            ScopedTimer timer(&stats, "propagate");
            backend->Propagate();
        }
        {
            ScopedTimer timer(&stats, "read-back");
            backend->Encode(levels, &fields, stats);
        }
        WriteNpy(args.outPath, fields[channel]);
        if (args.common.stats) PrintStats(stats, kernel, planes);
        return;
    }
    KernelStats kernel;
    Stats stats;
    ComplexPlane out;
    RecordingPlanes planes = PaperPlanes();
    if (args.noPropagate) {
        // DESIGN.md: --no-propagate is the field on the paper's plane z = z_w, whatever
        // hologram.wrp records the propagated result on.
        ComplexPlane wrp(layout.grid.width, layout.grid.height);
        ScopedTimer timer(&stats, "splat");
        SplatChannel(points, channel, options, layout, wrp, nullptr, &kernel);
        out = SlmWindow(wrp, layout);
    } else {
        {
            ScopedTimer timer(&stats, "plan");
            planes = ChooseRecordingPlanes(options, points, DefaultFrameCosts(options));
        }
        ScopedTimer timer(&stats, "splat+propagate");
        out = ChannelSlmField(points, channel, options, planes, &kernel);
    }
    WriteNpy(args.outPath, out);
    if (args.common.stats) PrintStats(stats, kernel, planes);
}

}  // namespace

void AddFieldCommand(CLI::App& app) {
    auto* command = app.add_subcommand("field", "complex SLM-plane field (or WRP) of a hologram-space point cloud");
    static FieldArgs args;
    AddCommonOptions(command, args.common);
    AddBackendOption(command, args.common);
    command->add_option("--points", args.pointsPath, "PLY point cloud in hologram space (or 'builtin')")->required();
    command->add_option("--out", args.outPath, "output .npy (H x W complex64)")->required();
    command->add_option("--channel", args.channel, "r, g or b (default g)");
    command->add_flag("--no-propagate", args.noPropagate, "write the WRP on the SLM window instead");
    command->callback([] { RunField(args); });
}

}  // namespace holo::cli
