// The host's per-point passes of a GPU frame (render.backend = "vulkan" with the GPU's rays):
// what the host still does with every point while the device does the rest, so that at 4e6
// points each pass must run on all cores. EstimateWrpEnergy (the colour balance of
// channel_power.json), CheckHologramPoints (the splat's input checks), CountOcclusion (the
// occlusion statistics). Points as bench/pointfield_bench.cpp's (uniform over the 1920 x 1080
// SLM, depths in [0, 9 mm]), every channel, random masks.
//
// Run:  ./build/release/holo_bench --benchmark_filter='BM_Host' --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "holo/core/options.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/splat/occlusion.h"
#include "holo/splat/pointfield.h"
#include "holo/util/config.h"

namespace holo {
namespace {

struct BenchPoints {
    HologramPoints points;
    std::vector<uint16_t> masks;
};

const BenchPoints& MakeHostPoints(int count) {
    static std::vector<std::pair<int, BenchPoints>> cache;
    for (auto& [n, points] : cache)
        if (n == count) return points;
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    BenchPoints h;
    h.points.reserve(std::size_t(count));
    for (int i = 0; i < count; ++i) {
        const double x = (unit(rng) - 0.5) * 1920 * 4.5e-6, y = (unit(rng) - 0.5) * 1080 * 4.5e-6;
        h.points.push_back(x, y, unit(rng) * 9e-3, float(unit(rng)), float(6.283 * unit(rng)), uint8_t(i % 3));
        h.masks.push_back(uint16_t(rng()));
    }
    cache.emplace_back(count, std::move(h));
    return cache.back().second;
}

RunOptions BenchOptions(bool paperAmplitude) {
    Config config;
    if (paperAmplitude) config.Set("hologram.amplitude=\"paper\"");
    return ParseRunOptions(config);
}

void BM_HostEstimateWrpEnergy(benchmark::State& state) {
    const BenchPoints& h = MakeHostPoints(int(state.range(0)));
    const RunOptions options = BenchOptions(state.range(1) != 0);
    for (auto _ : state) benchmark::DoNotOptimize(EstimateWrpEnergy(h.points, h.masks.data(), options));
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_HostEstimateWrpEnergy)
    ->ArgsProduct({{100000, 4000000}, {0, 1}})
    ->ArgNames({"points", "paper"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_HostCheckHologramPoints(benchmark::State& state) {
    const BenchPoints& h = MakeHostPoints(int(state.range(0)));
    for (auto _ : state) CheckHologramPoints(h.points);
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_HostCheckHologramPoints)->Arg(100000)->Arg(4000000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HostCountOcclusion(benchmark::State& state) {
    const BenchPoints& h = MakeHostPoints(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(CountOcclusion(h.masks));
    state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_HostCountOcclusion)->Arg(100000)->Arg(4000000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace holo
