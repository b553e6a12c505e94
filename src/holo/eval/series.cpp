#include "holo/eval/series.h"

#include <algorithm>
#include <chrono>

#include "holo/pipeline/sources.h"
#include "holo/encode/lut.h"
#include "holo/encode/phase.h"
#include "holo/pipeline/render.h"
#include "holo/util/timing.h"

namespace holo {

SeriesTiming RunSeries(const RunOptions& options, const std::vector<EvalView>& views,
                       const std::vector<int>& checkpoints,
                       const std::function<void(int, const std::vector<RgbPlanes>&)>& onCheckpoint) {
    const int width = options.slm.width, height = options.slm.height;
    FrameRenderer renderer(options, MakePointSource(options, ""));
    const std::array<Lut, kChannels> luts{Lut::Load(options.encode.lutFiles[0]),
                                          Lut::Load(options.encode.lutFiles[1]),
                                          Lut::Load(options.encode.lutFiles[2])};

    // Views grouped by pupil: one forward transform per frame, channel and pupil.
    std::vector<std::optional<Pupil>> pupils;
    std::vector<std::vector<std::size_t>> viewsOfPupil;
    for (std::size_t v = 0; v < views.size(); ++v) {
        auto it = std::find(pupils.begin(), pupils.end(), views[v].pupil);
        std::size_t g = std::size_t(it - pupils.begin());
        if (it == pupils.end()) pupils.push_back(views[v].pupil), viewsOfPupil.emplace_back();
        viewsOfPupil[g].push_back(v);
    }
    std::vector<std::array<std::vector<double>, kChannels>> sums(views.size());
    for (auto& s : sums)
        for (auto& plane : s) plane.assign(std::size_t(width) * height, 0.0);

    std::map<std::string, std::vector<double>> stageMs;
    std::vector<double> reconstructMs, points, fragments;
    double energyReference = 0.0;
    for (int f = 0; f < options.render.frames; ++f) {
        FrameResult frame = renderer.Render(f, false);
        for (auto& [stage, ms] : frame.stats.milliseconds) stageMs[stage].push_back(ms);
        points.push_back(double(frame.stats.counters["points"]));
        fragments.push_back(double(frame.stats.counters["fragments"]));

        auto start = std::chrono::steady_clock::now();
        // DESIGN.md "Colour and amplitude": each channel at its frame's laser power, relative
        // to the brightest channel of the first frame (any fixed unit does: scores are scaled).
        if (!(energyReference > 0.0)) energyReference = *std::max_element(frame.energy.begin(), frame.energy.end());
        for (int c = 0; c < kChannels; ++c) {
            const double power = options.reconstruct.channelPower == ChannelPower::Equal ? 1.0
                                 : energyReference > 0.0 ? frame.energy[c] / energyReference
                                                         : 0.0;
            if (power == 0.0) continue;  // black
            RealPlane phase = DecodePhase(frame.levels[c], width, height, luts[c]);
            for (std::size_t g = 0; g < pupils.size(); ++g) {
                std::vector<double> focus;
                for (std::size_t v : viewsOfPupil[g]) focus.push_back(views[v].focus);
                const Pupil* pupil = pupils[g] ? &*pupils[g] : nullptr;
                std::vector<RealPlane> images =
                    ReconstructChannel(std::span<const RealPlane>(&phase, 1), options.slm.wavelengths[c],
                                       options.slm.pitch, focus, options.propagate.padding, pupil,
                                       SharedPropagator(), std::span<const double>(&power, 1));
                for (std::size_t k = 0; k < focus.size(); ++k) {
                    std::vector<double>& sum = sums[viewsOfPupil[g][k]][c];
                    const RealPlane& image = images[k];
                    for (std::size_t p = 0; p < sum.size(); ++p) sum[p] += image.data[p];
                }
            }
        }
        reconstructMs.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());

        const int done = f + 1;
        if (std::find(checkpoints.begin(), checkpoints.end(), done) == checkpoints.end()) continue;
        std::vector<RgbPlanes> averaged(views.size());
        for (std::size_t v = 0; v < views.size(); ++v)
            for (int c = 0; c < kChannels; ++c) {
                RealPlane& plane = averaged[v].channel[c] = RealPlane(width, height);
                for (std::size_t p = 0; p < plane.size(); ++p) plane.data[p] = float(sums[v][c][p] / done);
            }
        onCheckpoint(done, averaged);
    }
    SeriesTiming timing;
    for (auto& [stage, values] : stageMs) timing.medianMs[stage] = Median(values);
    timing.reconstructMs = Median(reconstructMs);
    timing.pointsPerFrame = Median(points);
    timing.fragmentsPerFrame = Median(fragments);
    return timing;
}

}  // namespace holo
