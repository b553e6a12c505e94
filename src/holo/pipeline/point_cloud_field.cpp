#include "holo/pipeline/point_cloud_field.h"

#include <fmt/core.h>

#include "holo/encode/lut.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/pipeline/sources.h"

namespace holo {

void CheckFieldMemory(const RunOptions& options, double extraBytes) {
    WrpLayout grid = ChooseWrpLayout(options);
    CheckMemoryNeed(EstimateFieldBytes(options) + extraBytes,
                    fmt::format("slm.width x slm.height = {} x {} with hologram.wrp_distance = {} (a {} x {} WRP grid)",
                                options.slm.width, options.slm.height, options.hologram.wrpDistance, grid.grid.width,
                                grid.grid.height));
}

namespace {
// The splat's counters, as holo field --stats prints them.
void CountField(Stats& stats, const KernelStats& kernel, const RecordingPlanes& planes) {
    stats.Count("points", int64_t(kernel.points));
    stats.Count("fragments", int64_t(kernel.fragments));
    stats.Count("recording_planes", planes.Count());
}
}  // namespace

ComplexPlane PointCloudField(const HologramPoints& points, int channel, const RunOptions& options, bool propagate,
                             Stats* stats) {
    Stats local;
    Stats& timers = stats ? *stats : local;
    WrpLayout layout = ChooseWrpLayout(options);
    if (options.render.backend != RenderBackend::Cpu) {
        // Through the frame backend: every point goes to its own channel's plane, so the
        // chosen channel's plane holds exactly the CPU path's points.
        const std::array<Lut, kChannels> luts{Lut::Load(options.encode.lutFiles[0]), Lut::Load(options.encode.lutFiles[1]),
                                              Lut::Load(options.encode.lutFiles[2])};
        std::unique_ptr<FrameBackend> backend = MakeFrameBackend(options, layout, luts);
        KernelStats kernel;
        std::array<std::vector<uint8_t>, kChannels> levels;
        std::array<ComplexPlane, kChannels> fields;
        RecordingPlanes planes = PaperPlanes();  // without propagation: the paper's plane, as below
        if (propagate) {
            ScopedTimer timer(&timers, "plan");
            planes = ChooseRecordingPlanes(options, points, DefaultFrameCosts(options));
            backend->UsePlanes(planes);
        }
        {
            ScopedTimer timer(&timers, "splat");
            backend->Splat(points, nullptr, kernel);
        }
        if (propagate) {
            ScopedTimer timer(&timers, "propagate");
            backend->Propagate();
        }
        {
            ScopedTimer timer(&timers, "read-back");
            backend->Encode(levels, &fields, timers);
        }
        // The counters cover the three channels' planes here (every point goes to its own).
        CountField(timers, kernel, planes);
        return std::move(fields[channel]);
    }
    KernelStats kernel;
    ComplexPlane out;
    RecordingPlanes planes = PaperPlanes();
    if (!propagate) {
        // DESIGN.md: --no-propagate is the field on the paper's plane z = z_w, whatever
        // hologram.wrp records the propagated result on.
        ComplexPlane wrp(layout.grid.width, layout.grid.height);
        ScopedTimer timer(&timers, "splat");
        SplatChannel(points, channel, options, layout, wrp, nullptr, &kernel);
        out = SlmWindow(wrp, layout);
    } else {
        {
            ScopedTimer timer(&timers, "plan");
            planes = ChooseRecordingPlanes(options, points, DefaultFrameCosts(options));
        }
        ScopedTimer timer(&timers, "splat+propagate");
        out = ChannelSlmField(points, channel, options, planes, &kernel);
    }
    CountField(timers, kernel, planes);
    return out;
}

}  // namespace holo
