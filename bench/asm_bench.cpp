// Band-limited ASM propagation, WRP -> SLM (DESIGN.md "Propagation").
//
// BM_AsmPropagate/1920/1080 is the reference case: the WRP grid of a 1920 x 1080 SLM at 4.5 um
// with the default guard band, g = GuardBandPixels(slm, 0.01) = 158 on each side, rounded up by
// FftFriendlySize: 2240 x 1400. One iteration is PropagateInPlace by -z_w (forward FFT, one
// complex multiply with the cached transfer function, inverse FFT). Planning (FFTW_MEASURE) and
// the transfer function are made before the timed loop, which then runs once untimed to warm up.
// BM_AsmFftPair times the two FFTs alone, BM_AsmFromSpectrum one multiply plus the inverse FFT.
//
// Measured on the 2-core development machine (AMD EPYC VM, shared with three other engineers),
// Release build, `./build/release/holo_bench --benchmark_filter=Asm`, two runs started while the
// machine was 99 % idle (real-time median of 5 repetitions, min in brackets):
//   BM_AsmPropagate/1920/1080 (grid 2240 x 1400)   19.7 ms (19.4)   15.9 ms (15.3)
//   BM_AsmPropagate/512/512   (grid 840 x 840)      3.96 ms (3.89)   3.09 ms (3.00)
//   BM_AsmFftPair/1920/1080                        18.2 ms (18.1)   27.3 ms (13.8)
//   BM_AsmFromSpectrum/1920/1080                   11.2 ms (11.1)   18.0 ms (16.2)
// (the second run's last two rows were disturbed by another job starting). So one FFT is
// ~9 ms and the in-place multiply ~1.5 ms; the target of 25 ms per propagation holds on an idle
// machine. While the other engineers' builds ran (load 2-3) the same medians were 28-58 ms.
//
// BM_AsmPadding and BM_AsmTransferBuild compare the propagate.padding choices (docs/propagation.md
// "Accuracy"), `--benchmark_filter='AsmPadding|AsmTransferBuild'`, two runs at load 13-15 (so
// 5-7 times the idle times; read the ratios), median (min):
//   BM_AsmPadding/1920/1080/0 "guard"  (2240 x 1400)   93.5 ms (72.6)   132 ms (92.4)
//   BM_AsmPadding/1920/1080/1 "2x"     (3840 x 2160)    240 ms (207)    377 ms (284)
//   BM_AsmPadding/1920/1080/2 "linear" (4200 x 2500)    362 ms (316)    560 ms (423)
//   BM_AsmTransferBuild/1920/1080/0 (sampled)                           118 ms (84.2)
//   BM_AsmTransferBuild/1920/1080/1 (refined, "linear")                 557 ms (215)
// (those two built by hand with the Release flags while the project build ran). Run 3,
// ./build/release/holo_bench at load 8: "guard" 86.8 ms (73.8), "2x" 215 ms (165), "linear"
// 249 ms (234); builds 57.6 ms (35.9) and 127 ms (103); BM_AsmPropagate/1920/1080 54.1 ms.
// In the first run of "linear", allocating its grid every call took 840 of 1660 ms: hence the
// per-thread grid in PropagateWrpToSlm.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/slm.h"
#include "holo/pipeline/hologram.h"
#include "holo/propagate/asm.h"

namespace holo {
namespace {

constexpr double kWrpDistance = 0.01;

// The WRP grid of a width x height SLM (Luna pitch and wavelengths) with the guard band.
ComplexPlane WrpGrid(int width, int height) {
    SlmSpec slm;
    slm.width = width;
    slm.height = height;
    int guard = GuardBandPixels(slm, kWrpDistance);
    ComplexPlane field(FftFriendlySize(width + 2 * guard), FftFriendlySize(height + 2 * guard));
    std::mt19937 rng(1);
    std::normal_distribution<float> normal;
    for (Complex& v : field.data) v = Complex(normal(rng), normal(rng));
    return field;
}

// The fastest repetition, next to the median: on a machine shared with other jobs it is the
// one least disturbed by them.
double MinOf(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

void SetCounters(benchmark::State& state, const ComplexPlane& field) {
    state.counters["grid_w"] = field.width;
    state.counters["grid_h"] = field.height;
    state.counters["threads"] = SharedPropagator().Threads();
}

void BM_AsmPropagate(benchmark::State& state) {
    ComplexPlane field = WrpGrid(int(state.range(0)), int(state.range(1)));
    SlmSpec slm;
    AsmPropagator& asmp = SharedPropagator();
    asmp.PropagateInPlace(field, slm.wavelengths[1], -kWrpDistance, slm.pitch);  // plans, transfer, warm-up
    for (auto _ : state) {
        asmp.PropagateInPlace(field, slm.wavelengths[1], -kWrpDistance, slm.pitch);
        benchmark::DoNotOptimize(field.data.data());
        benchmark::ClobberMemory();
    }
    SetCounters(state, field);
}

void BM_AsmFftPair(benchmark::State& state) {
    // Zeros: an FFT's time does not depend on the values, and repeated unnormalised round trips
    // of anything else would overflow.
    ComplexPlane field = WrpGrid(int(state.range(0)), int(state.range(1)));
    std::fill(field.data.begin(), field.data.end(), Complex(0.0f));
    FftPlanCache plans(ResolveCacheDirectory(""), SharedPropagator().Threads());
    auto pair = plans.Get(field.width, field.height);
    pair->Forward(field.data.data());
    pair->Backward(field.data.data());
    for (auto _ : state) {
        pair->Forward(field.data.data());
        pair->Backward(field.data.data());
        benchmark::ClobberMemory();
    }
    SetCounters(state, field);
}

// One multiply (out of place) and one inverse FFT: what each further focus distance costs in a
// reconstruction's focal stack. Minus half of BM_AsmFftPair it is the multiply's cost.
void BM_AsmFromSpectrum(benchmark::State& state) {
    ComplexPlane spectrum = WrpGrid(int(state.range(0)), int(state.range(1)));
    ComplexPlane out(spectrum.width, spectrum.height);
    SlmSpec slm;
    AsmPropagator& asmp = SharedPropagator();
    asmp.FromSpectrum(spectrum, out, slm.wavelengths[1], -kWrpDistance, slm.pitch);
    for (auto _ : state) {
        asmp.FromSpectrum(spectrum, out, slm.wavelengths[1], -kWrpDistance, slm.pitch);
        benchmark::DoNotOptimize(out.data.data());
        benchmark::ClobberMemory();
    }
    SetCounters(state, spectrum);
}

// The pipeline's WRP -> SLM step (PropagateWrpToSlm) for each propagate.padding, range(2):
// 0 "guard" (the WRP grid in place), 1 "2x" (ChooseWrpLayout's grid of twice the SLM, in
// place), 2 "linear" (the WRP embedded in the larger grid, refined transfer function, window
// copied back; the allocation and copies are part of it). docs/propagation.md "Accuracy".
void BM_AsmPadding(benchmark::State& state) {
    RunOptions options;
    options.slm.width = int(state.range(0));
    options.slm.height = int(state.range(1));
    options.hologram.wrpDistance = kWrpDistance;
    options.propagate.padding = state.range(2) == 0 ? Padding::Guard
                                : state.range(2) == 1 ? Padding::Double
                                                      : Padding::Linear;
    WrpLayout layout = ChooseWrpLayout(options);
    ComplexPlane wrp(layout.grid.width, layout.grid.height);
    std::mt19937 rng(1);
    std::normal_distribution<float> normal;
    for (Complex& v : wrp.data) v = Complex(normal(rng), normal(rng));
    PropagateWrpToSlm(wrp, 1, options);  // plans, transfer, warm-up
    for (auto _ : state) {
        PropagateWrpToSlm(wrp, 1, options);
        benchmark::DoNotOptimize(wrp.data.data());
        benchmark::ClobberMemory();
    }
    PaddedLayout fft = ChoosePaddedLayout(wrp.width, wrp.height, options.slm.width, options.slm.height,
                                          options.slm.wavelengths[1], kWrpDistance, options.slm.pitch,
                                          Padding::Linear);
    state.counters["grid_w"] = options.propagate.padding == Padding::Linear ? fft.gridWidth : wrp.width;
    state.counters["grid_h"] = options.propagate.padding == Padding::Linear ? fft.gridHeight : wrp.height;
    state.counters["threads"] = SharedPropagator().Threads();
}

// Building one transfer function (once per wavelength, distance and grid; cached): range(2) 0
// samples H on the grid, 1 the refined kernel of "linear" on its 4200 x 2500 grid. Each
// iteration asks for a new distance, so nothing is reused; its own propagator has no disk
// cache, so that the build is timed without writing each refined one to disk.
void BM_AsmTransferBuild(benchmark::State& state) {
    RunOptions options;
    options.slm.width = int(state.range(0));
    options.slm.height = int(state.range(1));
    WrpLayout layout = ChooseWrpLayout(options);
    bool refined = state.range(2) == 1;
    PaddedLayout fft = ChoosePaddedLayout(layout.grid.width, layout.grid.height, options.slm.width,
                                          options.slm.height, options.slm.wavelengths[1], kWrpDistance,
                                          options.slm.pitch, Padding::Linear);
    int w = refined ? fft.gridWidth : layout.grid.width, h = refined ? fft.gridHeight : layout.grid.height;
    ComplexPlane spectrum(w, h), out(w, h);
    AsmSettings settings;
    settings.transferDiskBytes = 0;
    AsmPropagator asmp(settings);
    TransferSampling sampling = refined ? TransferSampling::Refined : TransferSampling::Grid;
    double z = -kWrpDistance;
    asmp.FromSpectrum(spectrum, out, options.slm.wavelengths[1], z, options.slm.pitch, nullptr,
                      BandLimit::Matsushima, sampling);  // plans
    for (auto _ : state) {
        z -= 1e-9;
        asmp.FromSpectrum(spectrum, out, options.slm.wavelengths[1], z, options.slm.pitch, nullptr,
                          BandLimit::Matsushima, sampling);
        benchmark::ClobberMemory();
    }
    state.counters["grid_w"] = w;
    state.counters["grid_h"] = h;
}

BENCHMARK(BM_AsmPadding)
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Args({1920, 1080, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ComputeStatistics("min", MinOf)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_AsmTransferBuild)
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3)
    ->Repetitions(3)
    ->ComputeStatistics("min", MinOf)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_AsmPropagate)
    ->Args({1920, 1080})
    ->Args({512, 512})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ComputeStatistics("min", MinOf)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_AsmFftPair)
    ->Args({1920, 1080})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ComputeStatistics("min", MinOf)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_AsmFromSpectrum)
    ->Args({1920, 1080})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ComputeStatistics("min", MinOf)
    ->ReportAggregatesOnly(true);

}  // namespace
}  // namespace holo
