// `holo points [CONFIG] --out FILE.ply [--frame F]`: the scattered, shaded, assigned and
// projected points of a scene: scene position, hologram-space x y z (z = z_w - d'), channel,
// amplitude, phase, disk radius, radiance. The file loads back into `holo field`. With
// --backend vulkan (or render.rays = "gpu") the rays that make and shade them run on the GPU.
#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/gpu/device_rays.h"
#include "holo/io/ply.h"
#include "holo/pipeline/sources.h"
#include "holo/project/pipeline.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace {

struct PointsArgs {
    CommonArgs common;
    std::string out;
    std::string scene, points, seed, scatter;
    int frame = 0;
    bool ascii = false;
};

void RunPoints(const PointsArgs& args) {
    std::vector<std::string> shortcuts;
    if (!args.scene.empty()) shortcuts.push_back("scene.file=" + TomlQuote(args.scene));
    if (!args.points.empty()) shortcuts.push_back("render.points=" + args.points);
    if (!args.seed.empty()) shortcuts.push_back("render.seed=" + args.seed);
    if (!args.scatter.empty()) shortcuts.push_back("render.scatter=" + TomlQuote(args.scatter));
    RunOptions options = LoadRunOptions(args.common, shortcuts);
    if (args.out.size() < 4 || args.out.substr(args.out.size() - 4) != ".ply")
        ThrowInput("--out {}: expected a .ply file", args.out);
    CheckMemoryNeed(EstimatePointBytes(options), fmt::format("render.points = {}", options.render.points));
    ThreadLimit threads(options.render.threads);
    PointPipeline pipeline(options);
    PointStats stats;
    FramePoints frame = pipeline.Frame(args.frame, &stats);
    const HologramPoints& h = frame.hologram;
    const ScenePoints& s = frame.scene;
    const size_t n = h.size();
    std::vector<double> z(n);
    for (size_t i = 0; i < n; ++i) z[i] = HologramZ(options.hologram.wrpDistance, h.depth[i]);
    PlyWriter writer(n);
    writer.Comment("holo points: hologram space x y z in metres (z = z_w - d'), scene position sx sy sz")
        .Comment(fmt::format("wrp_distance {:.17g}", options.hologram.wrpDistance))
        .Double("x", h.x)
        .Double("y", h.y)
        .Double("z", z)
        .Float("amplitude", h.amplitude)
        .Float("phase", h.phase)
        .Uchar("channel", h.channel)
        .Double("disk_radius", frame.diskRadius)
        .Float("sx", s.position[0])
        .Float("sy", s.position[1])
        .Float("sz", s.position[2])
        .Float("red", s.radiance[0])
        .Float("green", s.radiance[1])
        .Float("blue", s.radiance[2]);
    writer.Write(args.out, args.ascii ? PlyFormat::Ascii : PlyFormat::BinaryLittleEndian);
    if (args.common.stats) {
        // render.rays on the GPU: the device's own times beside the host's, and its name.
        const DeviceRays* gpuRays = pipeline.GpuRays();
        const std::string device =
            gpuRays ? fmt::format(
                          "  gpu_scatter {:.2f} ms  gpu_shade {:.2f} ms  gpu_project {:.2f} ms  rays on {}",
                          stats.gpuScatterMs, stats.gpuShadeMs, stats.gpuProjectMs, gpuRays->DeviceName())
                    : std::string("  rays on cpu");
        fmt::print(stderr, "points {}  rays {}  shadow rays {}  scatter {:.2f} ms  shade {:.2f} ms{}\n",
                   stats.points, stats.rays, stats.shadowRays, stats.scatterMs, stats.shadeMs, device);
    }
    fmt::print("{}: {} points\n", args.out, n);
}

}  // namespace

void AddPointsCommand(CLI::App& app) {
    auto* command = app.add_subcommand("points", "write a scene's scattered, shaded, projected points as PLY");
    static PointsArgs args;
    AddCommonOptions(command, args.common);
    AddBackendOption(command, args.common);  // vulkan: the rays on the GPU (render.rays = "auto")
    command->add_option("--out", args.out, "output .ply")->required();
    command->add_option("--scene", args.scene, "scene file (default: the demo scene)");
    command->add_option("--points", args.points, "n_p (render.points)");
    command->add_option("--seed", args.seed, "random seed (render.seed)");
    command->add_option("--scatter", args.scatter, "raycast | gbuffer | viewports:K | surface");
    command->add_option("--frame", args.frame, "frame index (time multiplexing)")->check(CLI::NonNegativeNumber);
    command->add_flag("--ascii", args.ascii, "write ascii PLY");
    command->callback([] { RunPoints(args); });
}

}  // namespace holo::cli
