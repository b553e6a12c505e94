// The public API's frame (include/holo/holo.h): holo::Renderer::RenderFrame of the demo scene at
// 1920 x 1080, 1e4 points, frames 0..7 per repetition after the same eight frames once as warm-up (scene, BVH,
// tables and FFT plans built outside the timed loop). bench/python_bench.py times the same
// frames through the Python module and compares medians.
//
// Run:  ./build/release/holo_bench --benchmark_filter=BM_ApiRenderFrame --benchmark_repetitions=10
#include <benchmark/benchmark.h>

#include <holo/holo.h>

#include <memory>
#include <vector>

namespace {

void BM_ApiRenderFrame(benchmark::State& state) {
    static std::unique_ptr<holo::Renderer> renderer;
    static std::vector<uint8_t> r, g, b;
    if (!renderer) {
        renderer = std::make_unique<holo::Renderer>(std::vector<std::string>{"render.points=10000"});
        r.resize(std::size_t(renderer->Width()) * renderer->Height()), g.resize(r.size()), b.resize(r.size());
        for (int f = 0; f < 8; ++f) renderer->RenderFrame(f, {{r.data(), g.data(), b.data()}, 0});
    }
    int frame = 0;
    for (auto _ : state) {
        renderer->RenderFrame(frame++ % 8, {{r.data(), g.data(), b.data()}, 0});
        benchmark::DoNotOptimize(r.data());
    }
}
BENCHMARK(BM_ApiRenderFrame)->Unit(benchmark::kMillisecond)->Iterations(8)->UseRealTime();

}  // namespace
