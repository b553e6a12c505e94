// File writers at the reference SLM size: a linear reconstruction as EXR (three 1920 x 1080
// channels, the default HALF + ZIP and FLOAT + ZIP), and timings.json's document printed and
// parsed back.
// Run: ./build/release/holo_bench --benchmark_filter='Exr|Json' --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "holo/io/exr.h"
#include "holo/util/json.h"

namespace holo {
namespace {

constexpr int kWidth = 1920, kHeight = 1080;

// A smooth image with grain, like a reconstruction's intensity.
RealPlane Intensity(int seed) {
    RealPlane plane(kWidth, kHeight);
    uint64_t state = uint64_t(seed);
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            const float grain = float(state >> 40) / 16777216.0f;
            plane(x, y) = 0.5f + 0.4f * std::sin(x * 0.01f + seed) * std::cos(y * 0.013f) + 0.1f * grain;
        }
    return plane;
}

void WriteExrBench(benchmark::State& state, ExrPixelType type) {
    const RealPlane r = Intensity(1), g = Intensity(2), b = Intensity(3);
    const std::string path = (std::filesystem::temp_directory_path() / "holo-bench.exr").string();
    for (auto _ : state) WriteExrRgb(path, r, g, b, {.pixelType = type, .compression = ExrCompression::Zip});
    state.counters["bytes"] = double(std::filesystem::file_size(path));
    std::filesystem::remove(path);
}
void BM_WriteExrHalfZip(benchmark::State& state) { WriteExrBench(state, ExrPixelType::Half); }
void BM_WriteExrFloatZip(benchmark::State& state) { WriteExrBench(state, ExrPixelType::Float); }
BENCHMARK(BM_WriteExrHalfZip)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WriteExrFloatZip)->Unit(benchmark::kMillisecond)->UseRealTime();

// timings.json of a 100-frame run: 100 frames of 12 stages and 6 counters.
Json Timings() {
    Json doc = Json::MakeObject();
    Json frames = Json::MakeArray();
    for (int f = 0; f < 100; ++f) {
        Json frame = Json::MakeObject();
        for (int s = 0; s < 12; ++s) frame["stage_" + std::to_string(s)] = 0.137 * (f + 1) * (s + 1);
        for (int c = 0; c < 6; ++c) frame["counter_" + std::to_string(c)] = int64_t(f) * 1000 + c;
        frames.Push(frame);
    }
    doc["frames"] = frames;
    doc["frames_rendered"] = 100;
    return doc;
}

void BM_JsonDump(benchmark::State& state) {
    const Json doc = Timings();
    for (auto _ : state) benchmark::DoNotOptimize(doc.Dump());
    state.counters["bytes"] = double(doc.Dump().size());
}
BENCHMARK(BM_JsonDump)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_JsonParse(benchmark::State& state) {
    const std::string text = Timings().Dump();
    for (auto _ : state) benchmark::DoNotOptimize(Json::Parse(text, "timings.json"));
}
BENCHMARK(BM_JsonParse)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace holo
