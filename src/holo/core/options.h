// One options struct for the run (STYLE.md): built once from the Config, then passed down.
// The core never reads global state. Keys and defaults are those of DESIGN.md
// "Configuration keys", plus holo's own additions documented in docs/config.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "holo/core/slm.h"

namespace holo {

class Config;

enum class TrigMode { Accurate, Fast };
// propagate.padding = "linear" | "guard" | "2x"; docs/propagation.md "Accuracy" has each one's
// error and cost.
enum class Padding { Guard, Double, Linear };
// How FFT plans are made (propagate/fft.h): "estimate" (the default: output bytes independent
// of the cache and the thread count) or "measure" (faster, last bits vary; uses FFTW wisdom).
enum class FftPlanner { Estimate, Measure };
enum class ScatterMethod { Raycast, Gbuffer, Viewports, Surface };  // render.scatter
enum class PointPhase { Random, Zero };                             // render.point_phase
enum class ChannelSelect { Importance, Even };                      // render.channel_select
// hologram.amplitude (DESIGN.md "Colour and amplitude"): a point's energy on the WRP fixed by
// its radiance whatever its disk's size, or the paper's constant amplitude on every pixel.
enum class AmplitudeRule { Energy, Paper };
// reconstruct.channel_power: each channel's reconstruction times the laser power its hologram
// set asks for (channel_power.json), or every channel at full power.
enum class ChannelPower { Hologram, Equal };

// hologram.wrp (docs/propagation.md "Recording planes"): the paper's one plane at z_w; the
// count and depths that the cost model finds fastest for the first frame's points; or a count K
// (0: straight onto the SLM plane), at hologram.wrp_depths when given, else where the cost
// model puts K planes.
enum class WrpMode { Paper, Auto, Count };
inline constexpr int kMaxRecordingPlanes = 16;

struct HologramOptions {
    double wrpDistance = 0.01;  // z_w, metres from the SLM
    double dMin = 0.0;          // remapped depth range behind the WRP, metres
    double dMax = 0.009;
    double radiusScale = 1.0;   // r of Eq. 5
    TrigMode trig = TrigMode::Accurate;
    bool inverseR = false;      // multiply each point's wave by 1/R
    AmplitudeRule amplitude = AmplitudeRule::Energy;
    WrpMode wrp = WrpMode::Auto;
    int wrpCount = 1;                // WrpMode::Count: K in 0..kMaxRecordingPlanes
    std::vector<double> wrpDepths;   // WrpMode::Count, optional: the K planes' depths d' (metres)
};

struct PropagateOptions {
    Padding padding = Padding::Linear;
    std::string cacheDir;  // FFTW wisdom; empty: $HOLO_CACHE_DIR or ~/.cache/holo
    FftPlanner fftPlanner = FftPlanner::Estimate;  // propagate.fft_planner
};

struct EncodeOptions {
    std::array<std::string, kChannels> lutFiles;  // empty: linear LUT
    bool doublePhase = false;                     // double-phase amplitude coding
};

struct LightOptions {
    enum class Type { Point, Directional } type = Type::Point;
    std::array<double, 3> position{0, 0, 0};   // point lights, scene units
    std::array<double, 3> direction{0, 0, -1}; // directional: the direction light travels
    std::array<double, 3> color{1, 1, 1};
    double intensity = 1.0;
};

struct SceneOptions {
    std::string file;  // empty: the built-in demo scene
    double dNear = 0.1;
    double dFar = 10.0;
    // Camera, used when the scene file has none (or when forced).
    bool hasCamera = false;  // any camera key given
    std::array<double, 3> cameraPosition{0, 0, 0};
    std::array<double, 3> cameraTarget{0, 0, -1};
    std::array<double, 3> cameraUp{0, 1, 0};
    double fovY = 40.0;  // degrees, vertical
    std::vector<LightOptions> lights;  // empty: lights from the file, else a default light
    std::array<double, 3> ambient{0.05, 0.05, 0.05};
    bool cameraFromFile = true;  // scene.camera_from_file: use the file's camera when it has one
};

enum class RenderBackend { Cpu, Vulkan };
// render.splat: how the Vulkan backend splats (docs/gpu.md): the compute kernel over 16 x 16
// tiles, or the paper's path, each disk 16 triangles from a mesh shader, blended additively.
enum class SplatPath { Compute, Mesh };
// render.rays: where the rays are cast (docs/gpu.md "Rays"). Auto: on the GPU when
// render.backend = "vulkan" and the device has ray tracing, else on the CPU.
enum class RayDevice { Auto, Cpu, Gpu };

struct RenderOptions {
    int64_t points = 100000;  // n_p per frame, all channels together
    int frames = 1;           // n_h
    uint64_t seed = 1;
    std::string scatter = "raycast";  // raycast | gbuffer | viewports:K | surface
    std::string imageSampling = "uniform";  // uniform | stratified | foveated
    std::array<double, 2> gaze{0.0, 0.0};   // foveation centre in NDC
    double foveaRadius = 0.1;               // NDC radius of full density
    double foveaFalloff = 4.0;              // density falloff with eccentricity
    bool occlusion = true;
    // render.visibility_weight: with occlusion, raycast and viewports:K points get amplitude x
    // sqrt(16 / visible segments), undoing their sampling density (proportional to the part of
    // the aperture that sees a surface); off: the paper's weights.
    bool visibilityWeight = false;
    int threads = 0;  // 0: all cores
    // render.backend: where splat, propagation and encoding run (docs/gpu.md).
    RenderBackend backend = RenderBackend::Cpu;
    SplatPath splat = SplatPath::Compute;  // render.splat; the CPU backend has only its kernel
    // render.rays: "auto" | "cpu" | "gpu" (the occlusion rays so far; docs/gpu.md "Rays").
    RayDevice rays = RayDevice::Auto;
    // render.device: which Vulkan device runs the backend and the rays: "auto" (a discrete GPU
    // first; under an MPI launcher, the rank's share of them), an index into the list `holo info
    // --devices` prints, or part of a device's name (docs/gpu.md "Choosing the device").
    std::string device = "auto";
    // Parsed from `scatter`: the method, and K of "viewports:K".
    ScatterMethod scatterMethod = ScatterMethod::Raycast;
    int viewportGrid = 0;
    PointPhase pointPhase = PointPhase::Random;  // phi_i: uniform per point, or zero
    // Colour channel per point: Eq. 2-3 (importance), or an even split over the channels
    // (the paper's Figure 5 baseline).
    ChannelSelect channelSelect = ChannelSelect::Importance;
    double gbufferScale = 0.25;  // gbuffer / viewports resolution as a fraction of the SLM's
};

struct ReconstructKeys {
    ChannelPower channelPower = ChannelPower::Hologram;
};

struct RunOptions {
    SlmSpec slm;
    HologramOptions hologram;
    PropagateOptions propagate;
    EncodeOptions encode;
    RenderOptions render;
    SceneOptions scene;
    ReconstructKeys reconstruct;
};

// Reads every known key from `config` (marking it read) and validates values; throws
// InputError naming the key. Does not call CheckAllRead(): the caller may read more keys.
RunOptions ParseRunOptions(Config& config);

// The options as a TOML document that ParseRunOptions reads back to the same values (written
// next to outputs so that a run can be repeated and reconstructed).
std::string ToToml(const RunOptions& options);

// Sets render.scatter and the method it names ("raycast", "gbuffer", "viewports:K" with K in
// 1..16, "surface"); throws InputError "where: render.scatter = ...: reason" otherwise.
void SetScatterMethod(RenderOptions& render, const std::string& scatter, const std::string& where = "render.scatter");

// Guard band of DESIGN.md "Propagation", in pixels: ceil(z_w tan(theta_max) / p), the
// largest over the three channels so that one WRP grid serves all three.
int GuardBandPixels(const SlmSpec& slm, double wrpDistance);

// The config spelling of `padding`: "guard", "2x" or "linear".
const char* PaddingName(Padding padding);

}  // namespace holo
