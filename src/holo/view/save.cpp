#include "holo/view/save.h"

#include <fmt/core.h>

#include <filesystem>

#include "holo/io/output_dir.h"
#include "holo/pipeline/hologram_files.h"
#include "holo/util/json.h"

namespace holo::view {

void SaveHolograms(const std::string& directory, const std::vector<HologramFramePtr>& frames,
                   const RunOptions& options, const Stats& stats) {
    StagedDirectory out(directory);
    std::vector<std::array<double, kChannels>> energy;
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const HologramFrame& frame = *frames[k];
        WritePhaseFrame(out, int(k), frame.levels, frame.width, frame.height);
        energy.push_back(frame.energy);
    }
    // timings.json with holo render's keys; the viewer keeps the last frame's stages only.
    Json timings = TimingsJson({stats}, int(frames.size()));
    Json viewer = Json::MakeObject();
    for (auto& [stage, ms] : stats.milliseconds) viewer[stage] = ms;
    timings["viewer_last_frame"] = viewer;
    RunOptions saved = options;
    saved.render.frames = int(frames.size());
    WriteRunFiles(out, timings, saved, energy);
    out.Commit();
}

std::string NextFreePath(const std::string& directory, const std::string& stem,
                         const std::string& extension) {
    namespace fs = std::filesystem;
    for (int k = 0;; ++k) {
        fs::path path = fs::path(directory) / fmt::format("{}_{:03d}{}", stem, k, extension);
        std::error_code ec;
        if (!fs::exists(path, ec)) return path.string();
    }
}

}  // namespace holo::view
