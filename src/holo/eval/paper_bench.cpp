#include "holo/eval/paper_bench.h"

#include <array>
#include <chrono>
#include <cmath>

#include "holo/pipeline/sources.h"
#include "holo/pipeline/render.h"
#include "holo/project/pipeline.h"
#include "holo/util/timing.h"

namespace holo {
namespace {

StageTiming Summarise(const std::vector<double>& samples) {
    StageTiming t;
    if (samples.empty()) return t;
    t.medianMs = Median(samples);
    double mean = 0.0;
    for (double v : samples) mean += v;
    mean /= double(samples.size());
    double var = 0.0;
    for (double v : samples) var += (v - mean) * (v - mean);
    t.sdMs = samples.size() > 1 ? std::sqrt(var / double(samples.size() - 1)) : 0.0;
    return t;
}

}  // namespace

std::vector<FrameStageTimes> BenchFrameStages(const RunOptions& options, const std::vector<int64_t>& points,
                                              int warmup, int repetitions) {
    std::vector<FrameStageTimes> out;
    for (int64_t n : points) {
        RunOptions o = options;
        o.render.points = n;
        FrameRenderer renderer(o, MakePointSource(o, ""));
        int frame = 0;
        for (int w = 0; w < warmup; ++w) renderer.Render(frame++, false);
        std::map<std::string, std::vector<double>> samples;
        std::vector<double> fragments, splatWithOcclusion;
        std::string device, planes;
        for (int r = 0; r < repetitions; ++r) {
            FrameResult result = renderer.Render(frame++, false);
            if (auto it = result.stats.labels.find("device"); it != result.stats.labels.end()) device = it->second;
            if (auto it = result.stats.labels.find("recording_planes"); it != result.stats.labels.end())
                planes = it->second;
            for (auto& [stage, ms] : result.stats.milliseconds) samples[stage].push_back(ms);
            auto count = result.stats.counters.find("fragments");
            fragments.push_back(count == result.stats.counters.end() ? 0.0 : double(count->second));
            double ms = 0.0;
            for (const char* stage : {"occlusion", "splat"})
                if (auto it = result.stats.milliseconds.find(stage); it != result.stats.milliseconds.end())
                    ms += it->second;
            splatWithOcclusion.push_back(ms);
        }
        FrameStageTimes times;
        times.points = n;
        times.device = device;
        times.planes = planes;
        for (auto& [stage, values] : samples) times.stages[stage] = Summarise(values);
        if (repetitions > 0) {
            times.fragments = Median(fragments);
            const double ms = Median(splatWithOcclusion);
            times.splatFragmentsPerSecond = ms > 0.0 ? times.fragments / (ms * 1e-3) : 0.0;
        }
        out.push_back(times);
    }
    return out;
}

std::vector<ScatterTiming> BenchScatterMethods(const RunOptions& options,
                                               const std::vector<std::string>& methods,
                                               const std::vector<int64_t>& points, int repetitions) {
    std::vector<ScatterTiming> out;
    Scene scene = LoadSceneFor(options.scene, LoadOptions{false});
    for (const std::string& method : methods) {
        RunOptions o = options;
        SetScatterMethod(o.render, method);
        PointPipeline pipeline(scene, o, LoadOptions{false});
        ScenePoints buffer;
        int frame = 0;
        for (int64_t n : points) {
            pipeline.GetScatterer().Scatter(frame++, n, buffer);  // warm-up: buffers, views
            std::vector<double> samples;
            for (int r = 0; r < repetitions; ++r) {
                auto start = std::chrono::steady_clock::now();
                pipeline.GetScatterer().Scatter(frame++, n, buffer);
                samples.push_back(
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                        .count());
            }
            out.push_back({method, n, Summarise(samples)});
        }
    }
    return out;
}

bool PaperTable2(int64_t points, const std::string& stage, StageTiming& out) {
    // n_p -> total, WRP, scattering, shading, propagation (ms, SD).
    static const std::map<int64_t, std::array<StageTiming, 5>> table{
        {10000, {{{10.28, 1.34}, {0.54, 0.05}, {0.57, 0.48}, {3.85, 0.82}, {5.18, 0.38}}}},
        {100000, {{{11.19, 0.74}, {1.59, 0.05}, {0.53, 0.07}, {3.81, 0.70}, {5.13, 0.06}}}},
        {500000, {{{16.29, 1.46}, {6.24, 0.32}, {0.74, 0.68}, {3.94, 0.76}, {5.23, 0.49}}}},
        {1000000, {{{22.66, 0.65}, {12.07, 0.06}, {0.90, 0.05}, {4.32, 0.61}, {5.20, 0.09}}}},
        {4000000, {{{45.25, 0.62}, {32.66, 0.06}, {1.90, 0.31}, {5.28, 0.37}, {5.20, 0.44}}}}};
    static const std::map<std::string, int> column{
        {"total", 0}, {"splat", 1}, {"scatter", 2}, {"shade", 3}, {"propagate", 4}};
    auto row = table.find(points);
    auto col = column.find(stage);
    if (row == table.end() || col == column.end()) return false;
    out = row->second[col->second];
    return true;
}

bool PaperTable5(int64_t points, const std::string& method, StageTiming& out) {
    // n_p -> viewports 2x2, 3x3, 4x4, 5x5, ours (ms, SD).
    static const std::map<int64_t, std::array<StageTiming, 5>> table{
        {10000, {{{2.04, 0.10}, {2.20, 0.10}, {2.38, 0.11}, {3.77, 0.08}, {0.57, 0.48}}}},
        {100000, {{{2.26, 0.06}, {2.25, 0.17}, {2.59, 0.67}, {3.83, 0.22}, {0.53, 0.07}}}},
        {500000, {{{2.43, 0.18}, {2.51, 0.13}, {2.84, 0.11}, {4.19, 0.13}, {0.74, 0.68}}}},
        {1000000, {{{2.74, 0.03}, {2.79, 0.07}, {3.09, 0.26}, {4.47, 0.10}, {0.90, 0.05}}}},
        {4000000, {{{4.41, 0.10}, {4.21, 0.14}, {4.53, 0.10}, {6.27, 0.39}, {1.90, 0.31}}}}};
    static const std::map<std::string, int> column{
        {"viewports:2", 0}, {"viewports:3", 1}, {"viewports:4", 2}, {"viewports:5", 3}, {"raycast", 4}};
    auto row = table.find(points);
    auto col = column.find(method);
    if (row == table.end() || col == column.end()) return false;
    out = row->second[col->second];
    return true;
}

}  // namespace holo
