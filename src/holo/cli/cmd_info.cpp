// `holo info [CONFIG] [--devices]`: the SLM, wavelengths, theta_max per channel, disk radii for
// a few depths, the guard band and the FFT grid sizes the run would use; with --devices, the
// Vulkan devices too and the one render.device chooses (docs/gpu.md "Choosing the device").
#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/core/builtin_points.h"
#include "holo/core/slm.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/project/assign_math.h"

namespace holo::cli {

namespace {

// The Vulkan devices, the chosen one marked: listed before anything is printed, so that a
// render.device naming none exits 2 with nothing else on the screen.
std::string DevicesText(const RunOptions& o) {
    std::optional<std::size_t> chosen;
    std::string why;
    const std::vector<GpuDeviceInfo> devices = ListVulkanDevices(o.render.device, chosen, why);
    if (devices.empty()) return fmt::format("Vulkan devices    none: {}\n", why);
    return fmt::format("Vulkan devices    render.device = \"{}\" takes the one marked *{}\n{}", o.render.device,
                       chosen ? "" : " (none is usable)", DescribeGpuDevices(devices, chosen));
}

void RunInfo(const CommonArgs& args, bool devices) {
    RunOptions o = LoadRunOptions(args);
    const std::string devicesText = devices ? DevicesText(o) : std::string();
    const SlmSpec& slm = o.slm;
    const HologramOptions& h = o.hologram;
    int guard = GuardBandPixels(slm, h.wrpDistance);
    fmt::print("SLM               {} x {} pixels, pitch {:.3f} um, {:.3f} x {:.3f} mm\n", slm.width, slm.height,
               slm.pitch * 1e6, slm.WidthMetres() * 1e3, slm.HeightMetres() * 1e3);
    fmt::print("WRP distance      {:.3f} mm; depth range d' in [{:.3f}, {:.3f}] mm behind the WRP; radius scale {}\n",
               h.wrpDistance * 1e3, h.dMin * 1e3, h.dMax * 1e3, h.radiusScale);
    fmt::print("channel  lambda/nm  theta_max/deg  tan(theta_max)  disk radius/px at d' =");
    const double depths[] = {0.001, 0.003, 0.005, 0.009};
    for (double d : depths) fmt::print(" {:>5.0f}mm", d * 1e3);
    fmt::print("\n");
    for (int c = 0; c < kChannels; ++c) {
        fmt::print("{:>7}  {:>9.1f}  {:>13.4f}  {:>14.6f}  {:>25}", ChannelName(c), slm.wavelengths[c] * 1e9,
                   slm.ThetaMax(c) * 180.0 / kPi, slm.TanThetaMax(c), "");
        for (double d : depths) fmt::print(" {:>7.1f}", DiskRadius(h.radiusScale, d, slm.TanThetaMax(c)) / slm.pitch);
        fmt::print("\n");
    }
    fmt::print("guard band        {} pixels each side (z_w tan(theta_max) / p, largest channel)\n", guard);
    const WrpLayout layout = ChooseWrpLayout(o);
    fmt::print("WRP grid          {} x {} pixels (SLM + guard band {} x {}, grown to an FFT size 2^a 3^b 5^c 7^d)\n",
               layout.grid.width, layout.grid.height, slm.width + 2 * guard, slm.height + 2 * guard);
    if (o.propagate.padding == Padding::Linear) {
        // PropagateWrpToSlm's larger grid, so that the kernel's tails do not wrap onto the SLM.
        PaddedLayout fft = ChoosePaddedLayout(layout.grid.width, layout.grid.height, slm.width, slm.height,
                                              slm.wavelengths[0], h.wrpDistance, slm.pitch, Padding::Linear);
        fmt::print("propagation grid  {} x {} pixels (propagate.padding = \"linear\": WRP + SLM - 1, FFT size)\n",
                   fft.gridWidth, fft.gridHeight);
    }
    // hologram.wrp (docs/propagation.md "Recording planes").
    const FrameCosts costs = DefaultFrameCosts(o);
    if (h.wrp == WrpMode::Auto) {
        const HologramPoints sample = BuiltinPoints(o, o.render.seed);
        fmt::print("recording planes  \"auto\": chosen at a run's first frame from its points' depths; for the\n"
                   "                  built-in points ({}) it is {}\n",
                   sample.size(), DescribePlanes(ChooseRecordingPlanes(o, sample, costs)));
    } else if (h.wrp == WrpMode::Paper) {
        fmt::print("recording planes  \"paper\": {}\n", DescribePlanes(PaperPlanes()));
    } else if (h.wrpCount == 0 || !h.wrpDepths.empty()) {
        fmt::print("recording planes  {}\n", DescribePlanes(ChooseRecordingPlanes(o, HologramPoints{}, costs)));
    } else {
        fmt::print("recording planes  {}, at the fewest-fragment depths of a run's first frame\n", h.wrpCount);
    }
    fmt::print("frame cost model  {:.3g} ns a fragment, {:.1f} ms a plane and channel, {:.1f} ms an inverse "
               "transform ({})\n",
               costs.fragment * 1e9, costs.plane * 1e3, costs.inverse * 1e3,
               MachineUnitCosts(o).measured ? "measured by holo bench --save-costs" : "built-in figures");
    fmt::print("{}", devicesText);
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
    auto* command = app.add_subcommand("info", "print the SLM, angles, disk radii, guard band and FFT sizes");
    static CommonArgs args;
    static bool devices = false;
    AddCommonOptions(command, args);
    command->add_flag("--devices", devices, "also list the Vulkan devices and the one render.device chooses");
    command->callback([] { RunInfo(args, devices); });
}

}  // namespace holo::cli
