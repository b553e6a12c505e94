// The public API (include/holo/holo.h) over the pipeline: options from assignments, the scene
// point source, the frame renderer, progressive accumulation.
#include <holo/holo.h>

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "holo/core/options.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {

struct Renderer::Impl {
    std::string configFile;
    std::vector<std::string> settings;  // in order; later ones win
    RunOptions options;
    std::unique_ptr<FrameRenderer> renderer;
    FrameTimings timings;
    std::array<double, kChannels> energy{};

    RunOptions Parse() const {
        Config config = configFile.empty() ? Config() : Config::FromFile(configFile);
        for (const std::string& s : settings) config.Set(s);
        RunOptions parsed = ParseRunOptions(config);
        config.CheckAllRead();
        return parsed;
    }
    void Reparse() {
        options = Parse();
        CheckMemory(options);
        renderer.reset();  // rebuilt (scene, BVH, tables) on the next frame
    }
    FrameRenderer& Get() {
        if (!renderer) renderer = std::make_unique<FrameRenderer>(options, MakePointSource(options, ""));
        return *renderer;
    }
    void Copy(const FrameResult& result, const PhaseBuffers& out) {
        const int w = options.slm.width, h = options.slm.height;
        const std::size_t stride = out.rowStride ? out.rowStride : std::size_t(w);
        if (stride < std::size_t(w)) throw Error(fmt::format("PhaseBuffers.rowStride = {} is below the width {}", stride, w));
        for (int c = 0; c < kChannels; ++c) {
            if (!out.channel[c]) throw Error(fmt::format("PhaseBuffers.channel[{}] is null", c));
            for (int j = 0; j < h; ++j)
                std::memcpy(out.channel[c] + std::size_t(j) * stride, result.levels[c].data() + std::size_t(j) * w,
                            std::size_t(w));
        }
        timings.milliseconds = result.stats.milliseconds;
        timings.counters = result.stats.counters;
        energy = result.energy;
    }
};

namespace {
// Library errors become holo::Error with the same one-line message.
template <typename F>
auto Guard(F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const InputError& e) {
        throw Error(e.what());
    }
}
}  // namespace

Renderer::Renderer(const std::vector<std::string>& settings, const std::string& configFile)
    : impl_(std::make_unique<Impl>()) {
    impl_->configFile = configFile;
    impl_->settings = settings;
    Guard([&] { impl_->Reparse(); });
}

Renderer::~Renderer() = default;

void Renderer::LoadScene(const std::string& path) {
    Guard([&] {
        impl_->settings.push_back("scene.file=" + TomlQuote(path));
        impl_->Reparse();
    });
}

void Renderer::SetCamera(const std::array<double, 3>& position, const std::array<double, 3>& target,
                         const std::array<double, 3>& up, double fovYDegrees) {
    Guard([&] {
        auto vec = [](const std::array<double, 3>& v) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v[0], v[1], v[2]); };
        impl_->settings.push_back("scene.camera_from_file=false");
        impl_->settings.push_back("scene.camera_position=" + vec(position));
        impl_->settings.push_back("scene.camera_target=" + vec(target));
        impl_->settings.push_back("scene.camera_up=" + vec(up));
        impl_->settings.push_back(fmt::format("scene.fov_y={:.17g}", fovYDegrees));
        impl_->Reparse();
    });
}

void Renderer::Set(const std::string& assignment) {
    Guard([&] {
        impl_->settings.push_back(assignment);
        try {
            impl_->Reparse();
        } catch (...) {
            impl_->settings.pop_back();  // keep the renderer usable with its previous settings
            impl_->options = impl_->Parse();
            throw;
        }
    });
}

int Renderer::Width() const { return impl_->options.slm.width; }
int Renderer::Height() const { return impl_->options.slm.height; }
std::size_t Renderer::RequiredBytes() const { return EstimateFrameBytes(impl_->options); }

void Renderer::RenderFrame(int frame, const PhaseBuffers& out) {
    Guard([&] {
        if (frame < 0) throw Error(fmt::format("RenderFrame: frame {} is negative", frame));
        impl_->Copy(impl_->Get().Render(frame, false), out);
    });
}

void Renderer::Refine(const PhaseBuffers& out) {
    Guard([&] {
        FrameRenderer& renderer = impl_->Get();
        impl_->Copy(renderer.Accumulate(renderer.AccumulatedFrames(), false), out);
    });
}

void Renderer::ResetAccumulation() {
    if (impl_->renderer) impl_->renderer->ResetAccumulation();
}

int Renderer::AccumulatedBatches() const { return impl_->renderer ? impl_->renderer->AccumulatedFrames() : 0; }

const FrameTimings& Renderer::LastTimings() const { return impl_->timings; }

std::array<double, 3> Renderer::LastChannelEnergy() const { return impl_->energy; }

}  // namespace holo
