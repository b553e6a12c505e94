// holo's public C++ API, for hosts that embed it (a game engine, a display driver): load a
// scene, set the camera and parameters, render a frame's three phase maps into buffers the
// caller owns, refine a still image progressively. This header includes only the standard
// library; everything else stays inside holo.
//
//   holo::Renderer renderer({"slm.width=960", "slm.height=540", "render.points=20000"});
//   renderer.LoadScene("");  // the built-in demo scene
//   renderer.SetCamera({0, 0.1, 2}, {0, 0, 0}, {0, 1, 0}, 40);
//   std::vector<uint8_t> r(renderer.Width() * renderer.Height()), g(r.size()), b(r.size());
//   renderer.RenderFrame(0, {r.data(), g.data(), b.data()});
//
// Errors: bad input (a key, a value, a file) throws holo::Error with a one-line message.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace holo {

class Error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// Three caller-owned phase maps (r, g, b), each Width() x Height() bytes, row-major, row 0 at
// the top (DESIGN.md pixel convention); `rowStride` bytes between rows (0: Width()).
struct PhaseBuffers {
    std::array<uint8_t*, 3> channel{};
    std::size_t rowStride = 0;
};

struct FrameTimings {
    std::map<std::string, double> milliseconds;  // scatter, shade, occlusion, splat, propagate, encode, total
    std::map<std::string, int64_t> counters;     // points, fragments, occlusion_rays, segments_culled, ...
};

class Renderer {
  public:
    // `settings`: "table.key=value" assignments (the keys of docs/config.md), applied after the
    // optional TOML file `configFile`. Throws Error for an unknown key or an impossible value,
    // and when a frame at these settings would not fit in memory (the message says how much
    // it needs).
    explicit Renderer(const std::vector<std::string>& settings = {}, const std::string& configFile = "");
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Loads a glTF/OBJ/PLY/COLLADA scene ("" for the built-in demo scene).
    void LoadScene(const std::string& path);
    // The camera (scene units, vertical field of view in degrees).
    void SetCamera(const std::array<double, 3>& position, const std::array<double, 3>& target,
                   const std::array<double, 3>& up, double fovYDegrees);
    // Changes one setting ("render.points=50000"); the next frame uses it.
    void Set(const std::string& assignment);

    int Width() const;
    int Height() const;
    // Bytes a frame needs at the current settings.
    std::size_t RequiredBytes() const;

    // Frame f of the time-multiplexed sequence (its random choices derive from (seed, f)):
    // three phase maps into `out`.
    void RenderFrame(int frame, const PhaseBuffers& out);

    // Progressive refinement of a still image: each call adds one more batch of
    // render.points points (batch b uses frame index b) to the accumulated wavefront, then
    // writes the phase maps of everything accumulated so far. Superposition makes k batches
    // equal to one frame of all their points. ResetAccumulation() starts again (call it when
    // the camera or the scene changes).
    void Refine(const PhaseBuffers& out);
    void ResetAccumulation();
    int AccumulatedBatches() const;

    const FrameTimings& LastTimings() const;
    // The energy each channel's recording planes received in the last frame (r, g, b; the raw
    // values of channel_power.json): a laser shows channel c at energy[c] / max over the run.
    std::array<double, 3> LastChannelEnergy() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace holo
