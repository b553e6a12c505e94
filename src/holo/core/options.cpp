#include "holo/core/options.h"

#include <cmath>
#include <filesystem>

#include "holo/util/config.h"
#include "holo/util/error.h"
#include "holo/util/limits.h"

namespace holo {
namespace {

std::array<double, 3> Vec3(Config& config, std::string_view key, std::array<double, 3> fallback) {
    auto values = config.GetDoubles(key, {fallback.begin(), fallback.end()});
    if (values.size() != 3) BadValue(config.Where(key), key, fmt::format("{} values", values.size()), "expected 3 numbers");
    for (double v : values)
        if (!std::isfinite(v)) BadValue(config.Where(key), key, fmt::format("{}", v), "must be finite");
    return {values[0], values[1], values[2]};
}

void RequirePositive(Config& config, std::string_view key, double value) {
    if (!(value > 0.0) || !std::isfinite(value))
        BadValue(config.Where(key), key, fmt::format("{}", value), "must be positive");
}

void RequireNonNegative(Config& config, std::string_view key, double value) {
    if (!(value >= 0.0) || !std::isfinite(value))
        BadValue(config.Where(key), key, fmt::format("{}", value), "must be zero or positive");
}

// Embree asserts on coordinates near float's range; refuse them here, naming the key.
void RequireSceneCoordinates(const std::string& where, std::string_view key, const std::array<double, 3>& v) {
    for (double c : v)
        if (!(std::abs(c) <= kMaxSceneCoordinate))
            BadValue(where, key, fmt::format("[{}, {}, {}]", v[0], v[1], v[2]),
                     fmt::format("coordinates must be within +-{:g} scene units", kMaxSceneCoordinate));
}

// The guard band grows with z_w (GuardBandPixels); a grid it cannot index is refused here.
void CheckGuardBand(Config& config, const SlmSpec& slm, double wrpDistance) {
    double guard = 0.0;
    for (int c = 0; c < kChannels; ++c) guard = std::max(guard, wrpDistance * slm.TanThetaMax(c) / slm.pitch);
    double width = slm.width + 2.0 * std::ceil(guard), height = slm.height + 2.0 * std::ceil(guard);
    if (!(width <= double(kMaxGridSide) && height <= double(kMaxGridSide) && width * height <= double(kMaxGridPixels)))
        BadValue(config.Where("hologram.wrp_distance"), "hologram.wrp_distance", fmt::format("{}", wrpDistance),
                 fmt::format("its guard band of {:.4g} pixels a side makes a {:.4g} x {:.4g} WRP grid, more than {} a "
                             "side or {} pixels",
                             std::ceil(guard), width, height, kMaxGridSide, kMaxGridPixels));
}

std::string ResolvePath(const Config& config, const std::string& path) {
    if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
    std::string base = config.BaseDirectory();
    return base.empty() ? path : (std::filesystem::path(base) / path).string();
}

SlmSpec ParseSlm(Config& config) {
    SlmSpec slm = SlmPreset(config.GetString("slm.preset", "holoeye-luna"));
    // Range-checked before the cast: 4294967424 would otherwise wrap to 128.
    for (auto [key, side] : {std::pair{"slm.width", &slm.width}, std::pair{"slm.height", &slm.height}}) {
        int64_t value = config.GetInt(key, *side);
        if (value < 1 || value > kMaxGridSide)
            BadValue(config.Where(key), key, fmt::format("{}", value), fmt::format("must be 1 to {}", kMaxGridSide));
        *side = int(value);
    }
    slm.pitch = config.GetDouble("slm.pitch", slm.pitch);
    auto lambdas = config.GetDoubles("slm.wavelengths", {slm.wavelengths.begin(), slm.wavelengths.end()});
    if (lambdas.size() != kChannels)
        BadValue(config.Where("slm.wavelengths"), "slm.wavelengths", fmt::format("{} values", lambdas.size()),
                 "expected 3 wavelengths (r, g, b) in metres");
    for (int c = 0; c < kChannels; ++c) slm.wavelengths[c] = lambdas[c];
    slm.Validate([&](std::string_view key) { return config.Where(key); });
    if (int64_t(slm.width) * slm.height > (int64_t(1) << 28))
        BadValue(config.Where("slm.width"), "slm.width x slm.height", fmt::format("{} x {}", slm.width, slm.height),
                 "more than 2^28 pixels");
    return slm;
}

}  // namespace

void SetScatterMethod(RenderOptions& render, const std::string& scatter, const std::string& where) {
    ScatterMethod method;
    int grid = 0;
    if (scatter == "raycast") method = ScatterMethod::Raycast;
    else if (scatter == "gbuffer") method = ScatterMethod::Gbuffer;
    else if (scatter == "surface") method = ScatterMethod::Surface;
    else if (scatter.rfind("viewports:", 0) == 0) {
        std::string k = scatter.substr(10);
        bool digits = !k.empty() && k.size() <= 3 && k.find_first_not_of("0123456789") == std::string::npos;
        grid = digits ? std::stoi(k) : 0;
        if (grid < 1 || grid > 16) BadValue(where, "render.scatter", scatter, "K of viewports:K must be 1 to 16");
        method = ScatterMethod::Viewports;
    } else {
        BadValue(where, "render.scatter", scatter, "expected \"raycast\", \"gbuffer\", \"viewports:K\" or \"surface\"");
    }
    render.scatter = scatter;
    render.scatterMethod = method;
    render.viewportGrid = grid;
}

const char* PaddingName(Padding padding) {
    switch (padding) {
        case Padding::Guard: return "guard";
        case Padding::Double: return "2x";
        case Padding::Linear: return "linear";
    }
    return "linear";
}

int GuardBandPixels(const SlmSpec& slm, double wrpDistance) {
    double guard = 0.0;
    for (int c = 0; c < kChannels; ++c) guard = std::max(guard, std::abs(wrpDistance) * slm.TanThetaMax(c) / slm.pitch);
    // ParseRunOptions refuses a z_w whose band does not fit (CheckGuardBand).
    HOLO_CHECK(guard <= double(kMaxGridSide));
    return int(std::ceil(guard - 1e-9));
}

// hologram.wrp = "paper" | "auto" | K, and hologram.wrp_depths = [d'...] (K of them, strictly
// increasing, within [0, z_w]: a plane at z_w - d' between the SLM and the paper's WRP). Under
// render.backend = "vulkan", "auto" is the paper's plane: the cost model's unit costs are the
// CPU's (docs/gpu.md).
static void ParseRecordingPlanes(Config& config, HologramOptions& h, bool vulkan) {
    const std::string key = "hologram.wrp";
    const toml::node* node = config.Has(key) ? config.GetNode(key) : nullptr;
    if (!node) {
        h.wrp = vulkan ? WrpMode::Paper : WrpMode::Auto;
    } else if (const auto* text = node->as_string()) {
        const std::string value = text->get();
        if (value == "paper") h.wrp = WrpMode::Paper;
        else if (value == "auto") h.wrp = vulkan ? WrpMode::Paper : WrpMode::Auto;
        else BadValue(config.Where(key), key, value, "expected \"paper\", \"auto\" or a count of planes 0 to 16");
    } else if (const auto* count = node->as_integer()) {
        const int64_t k = count->get();
        if (k < 0 || k > kMaxRecordingPlanes)
            BadValue(config.Where(key), key, fmt::format("{}", k), "expected a count of planes 0 to 16, \"paper\" or \"auto\"");
        h.wrp = WrpMode::Count;
        h.wrpCount = int(k);
    } else {
        BadValue(config.Where(key), key, "(not a string or integer)", "expected \"paper\", \"auto\" or a count of planes 0 to 16");
    }
    const std::string depthsKey = "hologram.wrp_depths";
    if (!config.Has(depthsKey)) return;
    h.wrpDepths = config.GetDoubles(depthsKey, {});
    if (h.wrp != WrpMode::Count || int(h.wrpDepths.size()) != h.wrpCount || h.wrpCount == 0)
        BadValue(config.Where(depthsKey), depthsKey, fmt::format("{} depths", h.wrpDepths.size()),
                 "needs hologram.wrp = K with K >= 1 and K depths");
    for (std::size_t k = 0; k < h.wrpDepths.size(); ++k) {
        const double d = h.wrpDepths[k];
        if (!std::isfinite(d) || d < 0.0 || d > h.wrpDistance || (k > 0 && !(d > h.wrpDepths[k - 1])))
            BadValue(config.Where(depthsKey), depthsKey, fmt::format("{}", d),
                     "expected increasing depths d' in [0, hologram.wrp_distance] (metres)");
    }
}

RunOptions ParseRunOptions(Config& config) {
    RunOptions o;
    o.slm = ParseSlm(config);

    HologramOptions& h = o.hologram;
    h.wrpDistance = config.GetDouble("hologram.wrp_distance", h.wrpDistance);
    RequireNonNegative(config, "hologram.wrp_distance", h.wrpDistance);
    CheckGuardBand(config, o.slm, h.wrpDistance);
    h.dMin = config.GetDouble("hologram.d_min", h.dMin);
    h.dMax = config.GetDouble("hologram.d_max", h.dMax);
    RequireNonNegative(config, "hologram.d_min", h.dMin);
    RequireNonNegative(config, "hologram.d_max", h.dMax);
    if (h.dMax < h.dMin)
        BadValue(config.Where("hologram.d_max"), "hologram.d_max", fmt::format("{}", h.dMax), "must not be below hologram.d_min");
    h.radiusScale = config.GetDouble("hologram.radius_scale", h.radiusScale);
    RequirePositive(config, "hologram.radius_scale", h.radiusScale);
    // A disk edge at r > 1 would carry spatial frequencies beyond the SLM's Nyquist limit
    // (sin(theta) > lambda / 2p): they alias instead of diffracting.
    if (h.radiusScale > 1.0)
        BadValue(config.Where("hologram.radius_scale"), "hologram.radius_scale", fmt::format("{}", h.radiusScale),
                 "must be in (0, 1]: beyond 1 the disk's edge exceeds the SLM's Nyquist frequency and aliases");
    std::string trig = config.GetString("hologram.trig", "accurate");
    if (trig == "accurate") h.trig = TrigMode::Accurate;
    else if (trig == "fast") h.trig = TrigMode::Fast;
    else BadValue(config.Where("hologram.trig"), "hologram.trig", trig, "expected \"accurate\" or \"fast\"");
    h.inverseR = config.GetBool("hologram.inverse_r", h.inverseR);
    std::string amplitude = config.GetString("hologram.amplitude", "energy");
    if (amplitude == "energy") h.amplitude = AmplitudeRule::Energy;
    else if (amplitude == "paper") h.amplitude = AmplitudeRule::Paper;
    else BadValue(config.Where("hologram.amplitude"), "hologram.amplitude", amplitude, "expected \"energy\" or \"paper\"");

    ParseRecordingPlanes(config, h, config.GetString("render.backend", "cpu") == "vulkan");

    std::string padding = config.GetString("propagate.padding", PaddingName(o.propagate.padding));
    if (padding == "linear") o.propagate.padding = Padding::Linear;
    else if (padding == "guard") o.propagate.padding = Padding::Guard;
    else if (padding == "2x") o.propagate.padding = Padding::Double;
    else
        BadValue(config.Where("propagate.padding"), "propagate.padding", padding,
                 "expected \"linear\", \"guard\" or \"2x\"");
    o.propagate.cacheDir = config.GetString("propagate.cache_dir", "");
    std::string planner = config.GetString("propagate.fft_planner", "estimate");
    if (planner == "estimate") o.propagate.fftPlanner = FftPlanner::Estimate;
    else if (planner == "measure") o.propagate.fftPlanner = FftPlanner::Measure;
    else BadValue(config.Where("propagate.fft_planner"), "propagate.fft_planner", planner,
                  "expected \"estimate\" or \"measure\"");
    std::string channelPower = config.GetString("reconstruct.channel_power", "hologram");
    if (channelPower == "hologram") o.reconstruct.channelPower = ChannelPower::Hologram;
    else if (channelPower == "equal") o.reconstruct.channelPower = ChannelPower::Equal;
    else BadValue(config.Where("reconstruct.channel_power"), "reconstruct.channel_power", channelPower,
                  "expected \"hologram\" or \"equal\"");

    auto luts = config.GetStrings("encode.lut", {"", "", ""});
    if (luts.size() != kChannels)
        BadValue(config.Where("encode.lut"), "encode.lut", fmt::format("{} files", luts.size()),
                 "expected 3 LUT files (r, g, b); \"\" for linear");
    for (int c = 0; c < kChannels; ++c) o.encode.lutFiles[c] = ResolvePath(config, luts[c]);
    o.encode.doublePhase = config.GetBool("encode.double_phase", false);

    RenderOptions& r = o.render;
    r.points = config.GetInt("render.points", r.points);
    if (r.points < 0 || r.points > kMaxPointsPerFrame)
        BadValue(config.Where("render.points"), "render.points", fmt::format("{}", r.points),
                 fmt::format("must be 0 to {}", kMaxPointsPerFrame));
    int64_t frames = config.GetInt("render.frames", r.frames);
    if (frames < 1 || frames > 100000)
        BadValue(config.Where("render.frames"), "render.frames", fmt::format("{}", frames), "must be between 1 and 100000");
    r.frames = int(frames);
    int64_t seed = config.GetInt("render.seed", int64_t(r.seed));
    if (seed < 0) BadValue(config.Where("render.seed"), "render.seed", fmt::format("{}", seed), "must be zero or positive");
    r.seed = uint64_t(seed);
    r.scatter = config.GetString("render.scatter", r.scatter);
    SetScatterMethod(r, r.scatter, config.Where("render.scatter"));
    std::string pointPhase = config.GetString("render.point_phase", "random");
    if (pointPhase == "random") r.pointPhase = PointPhase::Random;
    else if (pointPhase == "zero") r.pointPhase = PointPhase::Zero;
    else BadValue(config.Where("render.point_phase"), "render.point_phase", pointPhase, "expected \"random\" or \"zero\"");
    std::string channelSelect = config.GetString("render.channel_select", "importance");
    if (channelSelect == "importance") r.channelSelect = ChannelSelect::Importance;
    else if (channelSelect == "even") r.channelSelect = ChannelSelect::Even;
    else BadValue(config.Where("render.channel_select"), "render.channel_select", channelSelect, "expected \"importance\" or \"even\"");
    r.gbufferScale = config.GetDouble("render.gbuffer_scale", r.gbufferScale);
    if (!(r.gbufferScale > 0.0 && r.gbufferScale <= 4.0))
        BadValue(config.Where("render.gbuffer_scale"), "render.gbuffer_scale", fmt::format("{}", r.gbufferScale),
                 "must be above 0 and at most 4");
    r.imageSampling = config.GetString("render.image_sampling", r.imageSampling);
    if (r.imageSampling != "uniform" && r.imageSampling != "stratified" && r.imageSampling != "foveated")
        BadValue(config.Where("render.image_sampling"), "render.image_sampling", r.imageSampling,
                 "expected \"uniform\", \"stratified\" or \"foveated\"");
    auto gaze = config.GetDoubles("render.gaze", {r.gaze[0], r.gaze[1]});
    if (gaze.size() != 2) BadValue(config.Where("render.gaze"), "render.gaze", fmt::format("{} values", gaze.size()), "expected [x, y] in NDC");
    r.gaze = {gaze[0], gaze[1]};
    if (!(std::abs(r.gaze[0]) <= 1.0 && std::abs(r.gaze[1]) <= 1.0))
        BadValue(config.Where("render.gaze"), "render.gaze", fmt::format("[{}, {}]", r.gaze[0], r.gaze[1]),
                 "must lie in the image, NDC [-1, 1]^2");
    r.foveaRadius = config.GetDouble("render.fovea_radius", r.foveaRadius);
    RequirePositive(config, "render.fovea_radius", r.foveaRadius);
    r.foveaFalloff = config.GetDouble("render.fovea_falloff", r.foveaFalloff);
    RequireNonNegative(config, "render.fovea_falloff", r.foveaFalloff);
    r.occlusion = config.GetBool("render.occlusion", r.occlusion);
    r.visibilityWeight = config.GetBool("render.visibility_weight", r.visibilityWeight);
    int64_t threads = config.GetInt("render.threads", 0);
    if (threads < 0 || threads > 1024) BadValue(config.Where("render.threads"), "render.threads", fmt::format("{}", threads), "must be 0 (all cores) to 1024");
    r.threads = int(threads);
    const std::string backend = config.GetString("render.backend", "cpu");
    if (backend == "cpu") r.backend = RenderBackend::Cpu;
    else if (backend == "vulkan") r.backend = RenderBackend::Vulkan;
    else BadValue(config.Where("render.backend"), "render.backend", backend, "expected \"cpu\" or \"vulkan\"");
    const std::string splat = config.GetString("render.splat", "compute");
    if (splat == "compute") r.splat = SplatPath::Compute;
    else if (splat == "mesh") r.splat = SplatPath::Mesh;
    else BadValue(config.Where("render.splat"), "render.splat", splat, "expected \"compute\" or \"mesh\"");
    const std::string rays = config.GetString("render.rays", "auto");
    if (rays == "auto") r.rays = RayDevice::Auto;
    else if (rays == "cpu") r.rays = RayDevice::Cpu;
    else if (rays == "gpu") r.rays = RayDevice::Gpu;
    else BadValue(config.Where("render.rays"), "render.rays", rays, "expected \"auto\", \"cpu\" or \"gpu\"");
    // render.device: a string, or a device index as an integer (render.device = 1).
    if (const toml::node* device = config.Has("render.device") ? config.GetNode("render.device") : nullptr) {
        const auto* text = device->as_string();
        const auto* index = device->as_integer();
        if (text && !text->get().empty()) r.device = text->get();
        else if (index && index->get() >= 0) r.device = fmt::format("{}", index->get());
        else
            BadValue(config.Where("render.device"), "render.device", text ? "\"\"" : index ? fmt::format("{}", index->get()) : "?",
                     "expected \"auto\", a device index or part of a device name (holo info --devices)");
    }

    SceneOptions& s = o.scene;
    s.file = ResolvePath(config, config.GetString("scene.file", ""));
    s.dNear = config.GetDouble("scene.d_near", s.dNear);
    s.dFar = config.GetDouble("scene.d_far", s.dFar);
    RequirePositive(config, "scene.d_near", s.dNear);
    if (!(s.dFar > s.dNear))
        BadValue(config.Where("scene.d_far"), "scene.d_far", fmt::format("{}", s.dFar), "must be greater than scene.d_near");
    s.hasCamera = config.Has("scene.camera_position") || config.Has("scene.camera_target");
    s.cameraPosition = Vec3(config, "scene.camera_position", s.cameraPosition);
    s.cameraTarget = Vec3(config, "scene.camera_target", s.cameraTarget);
    s.cameraUp = Vec3(config, "scene.camera_up", s.cameraUp);
    RequireSceneCoordinates(config.Where("scene.camera_position"), "scene.camera_position", s.cameraPosition);
    RequireSceneCoordinates(config.Where("scene.camera_target"), "scene.camera_target", s.cameraTarget);
    s.fovY = config.GetDouble("scene.fov_y", s.fovY);
    if (!(s.fovY > 0.0 && s.fovY < 180.0))
        BadValue(config.Where("scene.fov_y"), "scene.fov_y", fmt::format("{}", s.fovY), "must be between 0 and 180 degrees");
    s.ambient = Vec3(config, "scene.ambient", s.ambient);
    for (int c = 0; c < 3; ++c)
        if (s.ambient[c] < 0.0)
            BadValue(config.Where("scene.ambient"), "scene.ambient", fmt::format("{}", s.ambient[c]), "must be zero or positive");
    s.cameraFromFile = config.GetBool("scene.camera_from_file", s.cameraFromFile);

    if (const toml::node* lights = config.GetNode("scene.lights")) {
        const toml::array* array = lights->as_array();
        if (!array) BadValue(config.Where("scene.lights"), "scene.lights", "?", "expected an array of tables [[scene.lights]]");
        int index = 0;
        for (const toml::node& item : *array) {
            std::string key = fmt::format("scene.lights[{}]", index++);
            const toml::table* t = item.as_table();
            if (!t) BadValue(config.Source(), key, "?", "expected a table");
            LightOptions light;
            for (auto&& [k, node] : *t) {
                std::string name(k.str());
                const toml::node& v = node;  // a lambda may not capture a structured binding in clang 14
                auto vec = [&](std::array<double, 3>& out) {
                    const toml::array* a = v.as_array();
                    if (!a || a->size() != 3) BadValue(config.Source(), key + "." + name, "?", "expected 3 numbers");
                    for (int i = 0; i < 3; ++i) {
                        auto d = (*a)[i].value<double>();
                        if (!d || !std::isfinite(*d)) BadValue(config.Source(), key + "." + name, "?", "expected 3 finite numbers");
                        out[i] = *d;
                    }
                };
                if (name == "type") {
                    auto type = v.value<std::string>();
                    if (type && *type == "point") light.type = LightOptions::Type::Point;
                    else if (type && *type == "directional") light.type = LightOptions::Type::Directional;
                    else BadValue(config.Source(), key + ".type", type.value_or("?"), "expected \"point\" or \"directional\"");
                } else if (name == "position") vec(light.position);
                else if (name == "direction") vec(light.direction);
                else if (name == "color") vec(light.color);
                else if (name == "intensity") {
                    auto d = v.value<double>();
                    if (!d || !(*d >= 0.0) || !(*d <= kMaxLightIntensity))
                        BadValue(config.Source(), key + ".intensity", d ? fmt::format("{}", *d) : "?",
                                 fmt::format("expected a number from 0 to {:g}", kMaxLightIntensity));
                    light.intensity = *d;
                } else {
                    ThrowInput("{}: unknown key '{}.{}'", config.Source(), key, name);
                }
            }
            RequireSceneCoordinates(config.Source(), key + ".position", light.position);
            for (int c = 0; c < 3; ++c)
                if (!(std::abs(light.color[c]) * light.intensity <= kMaxLightIntensity))
                    BadValue(config.Source(), key + ".color", fmt::format("{}", light.color[c]),
                             fmt::format("colour x intensity must be at most {:g}", kMaxLightIntensity));
            s.lights.push_back(light);
        }
    }
    return o;
}

}  // namespace holo

namespace holo {
namespace {

std::string TomlVec(const std::array<double, 3>& v) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v[0], v[1], v[2]); }

}  // namespace

std::string ToToml(const RunOptions& o) {
    std::string t;
    t += "# holo run configuration (resolved)\n[slm]\n";
    t += fmt::format("width = {}\nheight = {}\npitch = {:.17g}\n", o.slm.width, o.slm.height, o.slm.pitch);
    t += fmt::format("wavelengths = [{:.17g}, {:.17g}, {:.17g}]\n", o.slm.wavelengths[0], o.slm.wavelengths[1],
                     o.slm.wavelengths[2]);
    const HologramOptions& h = o.hologram;
    t += "\n[hologram]\n";
    t += fmt::format("wrp_distance = {:.17g}\nd_min = {:.17g}\nd_max = {:.17g}\nradius_scale = {:.17g}\n", h.wrpDistance,
                     h.dMin, h.dMax, h.radiusScale);
    t += fmt::format("trig = \"{}\"\ninverse_r = {}\n", h.trig == TrigMode::Fast ? "fast" : "accurate", h.inverseR);
    t += fmt::format("amplitude = \"{}\"\n", h.amplitude == AmplitudeRule::Paper ? "paper" : "energy");
    if (h.wrp == WrpMode::Count) {
        t += fmt::format("wrp = {}\n", h.wrpCount);
        if (!h.wrpDepths.empty()) t += fmt::format("wrp_depths = [{:.17g}]\n", fmt::join(h.wrpDepths, ", "));
    } else {
        t += fmt::format("wrp = \"{}\"\n", h.wrp == WrpMode::Paper ? "paper" : "auto");
    }
    t += "\n[propagate]\n";
    t += fmt::format("padding = \"{}\"\n", PaddingName(o.propagate.padding));
    if (!o.propagate.cacheDir.empty()) t += fmt::format("cache_dir = {}\n", TomlQuote(o.propagate.cacheDir));
    t += fmt::format("fft_planner = \"{}\"\n", o.propagate.fftPlanner == FftPlanner::Measure ? "measure" : "estimate");
    t += "\n[reconstruct]\n";
    t += fmt::format("channel_power = \"{}\"\n", o.reconstruct.channelPower == ChannelPower::Equal ? "equal" : "hologram");
    t += "\n[encode]\n";
    t += fmt::format("lut = [{}, {}, {}]\ndouble_phase = {}\n", TomlQuote(o.encode.lutFiles[0]),
                     TomlQuote(o.encode.lutFiles[1]), TomlQuote(o.encode.lutFiles[2]), o.encode.doublePhase);
    const RenderOptions& r = o.render;
    t += "\n[render]\n";
    t += fmt::format("points = {}\nframes = {}\nseed = {}\nscatter = {}\nimage_sampling = {}\n", r.points, r.frames,
                     r.seed, TomlQuote(r.scatter), TomlQuote(r.imageSampling));
    t += fmt::format("gaze = [{:.17g}, {:.17g}]\nfovea_radius = {:.17g}\nfovea_falloff = {:.17g}\nocclusion = {}\n",
                     r.gaze[0], r.gaze[1], r.foveaRadius, r.foveaFalloff, r.occlusion);
    t += fmt::format("point_phase = \"{}\"\ngbuffer_scale = {:.17g}\n", r.pointPhase == PointPhase::Zero ? "zero" : "random",
                     r.gbufferScale);
    t += fmt::format("channel_select = \"{}\"\n", r.channelSelect == ChannelSelect::Even ? "even" : "importance");
    t += fmt::format("visibility_weight = {}\n", r.visibilityWeight);
    t += fmt::format("backend = \"{}\"\n", r.backend == RenderBackend::Vulkan ? "vulkan" : "cpu");
    t += fmt::format("splat = \"{}\"\n", r.splat == SplatPath::Mesh ? "mesh" : "compute");
    t += fmt::format("rays = \"{}\"\n", r.rays == RayDevice::Gpu ? "gpu" : r.rays == RayDevice::Cpu ? "cpu" : "auto");
    t += fmt::format("device = {}\n", TomlQuote(r.device));
    const SceneOptions& s = o.scene;
    t += "\n[scene]\n";
    if (!s.file.empty()) t += fmt::format("file = {}\n", TomlQuote(s.file));
    t += fmt::format("d_near = {:.17g}\nd_far = {:.17g}\n", s.dNear, s.dFar);
    if (s.hasCamera)
        t += fmt::format("camera_position = {}\ncamera_target = {}\n", TomlVec(s.cameraPosition), TomlVec(s.cameraTarget));
    t += fmt::format("camera_up = {}\nfov_y = {:.17g}\nambient = {}\ncamera_from_file = {}\n", TomlVec(s.cameraUp), s.fovY,
                     TomlVec(s.ambient), s.cameraFromFile);
    for (const LightOptions& l : s.lights) {
        t += "\n[[scene.lights]]\n";
        t += fmt::format("type = \"{}\"\n", l.type == LightOptions::Type::Directional ? "directional" : "point");
        t += fmt::format("position = {}\ndirection = {}\ncolor = {}\nintensity = {:.17g}\n", TomlVec(l.position),
                         TomlVec(l.direction), TomlVec(l.color), l.intensity);
    }
    return t;
}

}  // namespace holo
