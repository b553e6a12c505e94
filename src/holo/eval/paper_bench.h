// The paper's timing tables on this machine (`holo bench`): Table 2, the per-stage times of one
// frame (n_h = 1, all three channels) over the n_p sweep, and Table 5, the scattering time of
// raycast against viewports:K over n_p. Medians and standard deviations of repeated runs after
// a warm-up; scene loading, acceleration structures and FFT plans are left out.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "holo/core/options.h"

namespace holo {

struct StageTiming {
    double medianMs = 0.0;
    double sdMs = 0.0;
};

struct FrameStageTimes {
    int64_t points = 0;
    std::map<std::string, StageTiming>
        stages;  // scatter, shade, project, occlusion, splat, propagate, encode, total
    double fragments = 0.0;  // disk pixels splatted per frame (median), all three channels
    // fragments over the median of (occlusion + splat) per frame: occlusion rays included
    double splatFragmentsPerSecond = 0.0;
    std::string device;  // the GPU backend's device name; empty on the CPU backend
    std::string planes;  // the recording planes the renderer chose (DescribePlanes)
};

// One FrameRenderer with the scene point source of `options` per n_p: `warmup` frames untimed,
// then `repetitions` frames timed (each a new frame index, as a running renderer sees).
std::vector<FrameStageTimes> BenchFrameStages(const RunOptions& options, const std::vector<int64_t>& points,
                                              int warmup, int repetitions);

struct ScatterTiming {
    std::string method;
    int64_t points = 0;
    StageTiming time;
};

// Scattering alone (the Scatterer of each method, viewports:K shading its views as part of
// it), per method and n_p.
std::vector<ScatterTiming> BenchScatterMethods(const RunOptions& options,
                                               const std::vector<std::string>& methods,
                                               const std::vector<int64_t>& points, int repetitions);

// The paper's RTX 4090 figures (milliseconds, mean and SD) for the tables' side-by-side columns.
// Table 2 stages: total, splat ("WRP computation"), scatter, shade, propagate.
bool PaperTable2(int64_t points, const std::string& stage, StageTiming& out);
// Table 5: method "raycast" or "viewports:K", K = 2..5.
bool PaperTable5(int64_t points, const std::string& method, StageTiming& out);

}  // namespace holo
