// `holo field [CONFIG] --points FILE.ply --out FILE.npy [--channel r|g|b] [--no-propagate]`:
// the complex SLM-plane field of a point cloud given in hologram space (DESIGN.md), or with
// --no-propagate the WRP on the SLM's window. No occlusion.
#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/core/builtin_points.h"
#include "holo/io/hologram_ply.h"
#include "holo/io/npy.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/point_cloud_field.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace {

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
    CheckFieldMemory(options, args.pointsPath == "builtin" ? EstimatePointBytes(options) : 0.0);
    HologramPoints points = args.pointsPath == "builtin" ? BuiltinPoints(options, options.render.seed)
                                                         : ReadHologramPly(args.pointsPath, options.hologram.wrpDistance);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));
    Stats stats;
    ComplexPlane out = PointCloudField(points, channel, options, !args.noPropagate, &stats);
    WriteNpy(args.outPath, out);
    if (args.common.stats) {
        CountPropagatorSetup(stats);
        fmt::print(stderr, "{}", stats.Table());
    }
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
