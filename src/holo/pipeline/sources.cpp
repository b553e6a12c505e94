#include "holo/pipeline/sources.h"

#include <unistd.h>

#include <memory>

#include "holo/core/builtin_points.h"
#include "holo/io/hologram_ply.h"
#include "holo/project/pipeline.h"
#include "holo/splat/occlusion.h"
#include "holo/util/error.h"

namespace holo {

PointSource MakePointSource(const RunOptions& options, const std::string& input) {
    if (input == "builtin") {
        // New random phases every frame: time multiplexing averages the speckle.
        auto storage = std::make_shared<HologramPoints>();
        return [options, storage](int frame, Stats&) {
            *storage = BuiltinPoints(options, options.render.seed * 1000003ull + uint64_t(frame));
            return SplatInput{storage.get(), nullptr};
        };
    }
    if (!input.empty()) return FixedPoints(ReadHologramPly(input, options.hologram.wrpDistance));
    // The scene: loaded once (the demo scene when scene.file is empty), points per frame.
    auto pipeline = std::make_shared<PointPipeline>(options);
    auto frame = std::make_shared<FramePoints>();
    auto masks = std::make_shared<std::vector<uint16_t>>();
    return [pipeline, frame, masks](int f, Stats& stats) {
        PointStats pointStats;
        pipeline->Frame(f, *frame, &pointStats);
        stats.AddTime("scatter", pointStats.scatterMs);
        stats.AddTime("shade", pointStats.shadeMs);
        stats.AddTime("project", pointStats.projectMs);
        stats.Count("rays", int64_t(pointStats.rays));
        stats.Count("shadow_rays", int64_t(pointStats.shadowRays));
        const RunOptions& o = pipeline->Options();
        if (!o.render.occlusion) return SplatInput{&frame->hologram, nullptr};
        ScopedTimer timer(&stats, "occlusion");
        OcclusionSettings settings;
        settings.seed = o.render.seed;
        settings.frame = uint64_t(f);
        settings.bias = pipeline->GetLighting().shadowBias;
        settings.coneRadius = OcclusionConeRadii(o.slm, o.hologram.radiusScale);
        OcclusionStats occlusion = ComputeSegmentMasks(pipeline->Tracer(), frame->camera, frame->scene,
                                                       frame->hologram.channel.data(), settings, *masks);
        stats.Count("occlusion_rays", int64_t(occlusion.rays));
        stats.Count("segments_culled", int64_t(occlusion.segmentsCulled));
        const bool weighted = o.render.visibilityWeight && (o.render.scatterMethod == ScatterMethod::Raycast ||
                                                            o.render.scatterMethod == ScatterMethod::Viewports);
        if (weighted) ApplyVisibilityWeights(*masks, frame->hologram.amplitude);
        return SplatInput{&frame->hologram, masks->data()};
    };
}

void CheckMemory(const RunOptions& options) {
    std::size_t need = EstimateFrameBytes(options);
    long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
    std::size_t have = pages > 0 && pageSize > 0 ? std::size_t(pages) * std::size_t(pageSize) : 0;
    if (have && need > have * 8 / 10)
        ThrowInput("render.points = {} at {} x {}: needs about {:.1f} GiB, this machine has {:.1f} GiB",
                   options.render.points, options.slm.width, options.slm.height, double(need) / (1 << 30),
                   double(have) / (1 << 30));
}


}  // namespace holo
