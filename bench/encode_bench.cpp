// Encoding and metrics at the reference SLM size (1920 x 1080, one channel unless noted).
// Run: ./build/release/holo_bench --benchmark_filter='Encode|Ssim|Png'
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "holo/encode/double_phase.h"
#include "holo/encode/phase.h"
#include "holo/io/png.h"
#include "holo/metrics/quality.h"

namespace holo {
namespace {

constexpr int kWidth = 1920, kHeight = 1080;

ComplexPlane Field() {
    ComplexPlane field(kWidth, kHeight);
    uint64_t state = 1;
    for (Complex& u : field.data) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        const float phase = float(state >> 40) * float(6.283185307179586 / 16777216.0);
        u = std::polar(0.5f + 0.5f * float((state >> 8) & 0xffff) / 65535.0f, phase);
    }
    return field;
}

void BM_EncodePhase(benchmark::State& state) {
    const ComplexPlane field = Field();
    const Lut lut = Lut::Linear();
    std::vector<uint8_t> levels(field.size());
    for (auto _ : state) {
        EncodePhase(field, lut, levels);
        benchmark::DoNotOptimize(levels.data());
    }
    state.SetItemsProcessed(state.iterations() * int64_t(field.size()));
}
BENCHMARK(BM_EncodePhase)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeDoublePhase(benchmark::State& state) {
    const ComplexPlane field = Field();
    const Lut lut = Lut::Linear();
    for (auto _ : state) benchmark::DoNotOptimize(EncodeDoublePhase(field, lut));
    state.SetItemsProcessed(state.iterations() * int64_t(field.size()));
}
BENCHMARK(BM_EncodeDoublePhase)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SsimRgb(benchmark::State& state) {
    std::vector<RealPlane> a(3, RealPlane(kWidth, kHeight)), b(3, RealPlane(kWidth, kHeight));
    for (int c = 0; c < 3; ++c)
        for (std::size_t k = 0; k < a[c].size(); ++k) {
            a[c].data[k] = float(k % 251) / 251.0f;
            b[c].data[k] = float((k + c) % 241) / 241.0f;
        }
    for (auto _ : state) benchmark::DoNotOptimize(Ssim(a, b, 1.0));
}
BENCHMARK(BM_SsimRgb)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WritePhasePng(benchmark::State& state) {
    const std::vector<uint8_t> levels = EncodePhase(Field(), Lut::Linear());
    const Image image = PhaseImage(levels, kWidth, kHeight);
    const std::string path = (std::filesystem::temp_directory_path() / "holo_bench_phase.png").string();
    const PngWriteOptions options{.compressionLevel = int(state.range(0)),
                                  .adaptiveFilter = state.range(1) != 0};
    for (auto _ : state) WritePng(path, image, options);
}
BENCHMARK(BM_WritePhasePng)->Args({6, 1})->Args({1, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// A reconstruction as holo reconstruct writes it: 1920 x 1080 RGB, sRGB, adaptive filters,
// level 6. The image: a dim smooth scene times speckle (exponentially distributed
// intensities, each pixel two thirds its own draw and a third its left neighbour's), which
// deflates to about 0.8 of its rows (the demo's reconstructions: 0.86 to 0.94).
void BM_WriteReconstructionPng(benchmark::State& state) {
    std::vector<RealPlane> planes(3, RealPlane(kWidth, kHeight));
    uint64_t seed = 11;
    auto exponential = [&seed] {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        return -std::log((double(seed >> 11) + 0.5) * 0x1.0p-53);
    };
    for (int c = 0; c < 3; ++c) {
        RealPlane draws(kWidth, kHeight);
        for (float& v : draws.data) v = float(exponential());
        for (int j = 0; j < kHeight; ++j)
            for (int i = 0; i < kWidth; ++i) {
                const double x = double(i) / kWidth, y = double(j) / kHeight;
                const double scene = 0.02 + 0.12 * std::exp(-((x - 0.4) * (x - 0.4) + (y - 0.5) * (y - 0.5)) * 12.0);
                const double grain = (2.0 * draws(i, j) + draws(i > 0 ? i - 1 : i, j)) / 3.0;
                planes[std::size_t(c)](i, j) = float(scene * (1.0 - 0.2 * c) * grain);
            }
    }
    const Image image = ImageFromPlanes(planes, 8, Transfer::Srgb);
    const std::string path = (std::filesystem::temp_directory_path() / "holo_bench_reconstruction.png").string();
    for (auto _ : state) WritePng(path, image, {.srgbChunk = true});
}
BENCHMARK(BM_WriteReconstructionPng)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace holo
