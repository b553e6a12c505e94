#include "holo/batch/job.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "holo/scene/load.h"
#include "holo/util/config.h"
#include "holo/util/error.h"
#include "holo/util/limits.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxItems = 10000000;

// A TOML table read strictly: each key taken once by type, and Finish() refuses the rest.
class TableReader {
  public:
    TableReader(const toml::table& table, std::string where, std::string key)
        : table_(table), where_(std::move(where)), key_(std::move(key)) {}

    const toml::node* Take(const std::string& name) {
        taken_.insert(name);
        return table_.get(name);
    }
    bool Has(const std::string& name) const { return table_.get(name) != nullptr; }
    [[noreturn]] void Bad(const std::string& name, const std::string& value, const std::string& reason) const {
        BadValue(where_, Key(name), value, reason);
    }
    std::string Key(const std::string& name) const { return key_ + "." + name; }
    const std::string& Where() const { return where_; }

    double Number(const std::string& name, double fallback) {
        const toml::node* node = Take(name);
        if (!node) return fallback;
        std::optional<double> v = node->value<double>();
        if (!node->is_number() || !v || !std::isfinite(*v)) Bad(name, Text(*node), "expected a finite number");
        return *v;
    }
    int64_t Integer(const std::string& name, int64_t fallback, int64_t low, int64_t high) {
        const toml::node* node = Take(name);
        if (!node) return fallback;
        std::optional<int64_t> v = node->value_exact<int64_t>();
        if (!v) Bad(name, Text(*node), "expected an integer");
        if (*v < low || *v > high) Bad(name, Text(*node), fmt::format("must be {} to {}", low, high));
        return *v;
    }
    std::string String(const std::string& name, std::string fallback) {
        const toml::node* node = Take(name);
        if (!node) return fallback;
        std::optional<std::string> v = node->value_exact<std::string>();
        if (!v) Bad(name, Text(*node), "expected a string");
        return *v;
    }
    bool Bool(const std::string& name, bool fallback) {
        const toml::node* node = Take(name);
        if (!node) return fallback;
        std::optional<bool> v = node->value_exact<bool>();
        if (!v) Bad(name, Text(*node), "expected true or false");
        return *v;
    }
    Vec3 Point(const std::string& name, Vec3 fallback) {
        const toml::node* node = Take(name);
        if (!node) return fallback;
        const toml::array* a = node->as_array();
        if (!a || a->size() != 3) Bad(name, Text(*node), "expected 3 numbers");
        double v[3];
        for (std::size_t i = 0; i < 3; ++i) {
            std::optional<double> d = (*a)[i].value<double>();
            if (!(*a)[i].is_number() || !d || !(std::abs(*d) <= kMaxSceneCoordinate))
                Bad(name, Text(*node), fmt::format("expected 3 numbers within +-{:g}", kMaxSceneCoordinate));
            v[i] = *d;
        }
        return {v[0], v[1], v[2]};
    }
    const toml::table* Table(const std::string& name) {
        const toml::node* node = Take(name);
        if (node && !node->is_table()) Bad(name, Text(*node), "expected a table");
        return node ? node->as_table() : nullptr;
    }
    // Refuses every key nobody took.
    void Finish() const {
        for (auto&& [k, node] : table_)
            if (!taken_.count(std::string(k.str())))
                ThrowInput("{}: unknown key '{}'", where_, Key(std::string(k.str())));
    }

    static std::string Text(const toml::node& node) {
        std::ostringstream out;
        node.visit([&](auto&& value) { out << value; });
        return out.str();
    }

  private:
    const toml::table& table_;
    std::string where_, key_;
    std::set<std::string> taken_;
};

// One [[batch.scenes]] entry before expansion.
struct SceneSpec {
    std::string name;
    std::string file;  // empty: the demo scene
    int subframes = 0; // n_h; 0: render.frames of the base
    std::optional<Orbit> orbit;
    std::vector<CameraKey> path;
    PathInterpolation interpolation = PathInterpolation::Linear;
    int pathFrames = 0;  // 0: from the first key to the last at the frame rate
    int animation = -1;
    int animationFrames = 0;
    double animationStart = 0.0;
};

bool ValidName(const std::string& name) {
    if (name.empty() || name.size() > 64 || name[0] == '.') return false;
    return std::all_of(name.begin(), name.end(),
                       [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'; });
}

Orbit ReadOrbit(TableReader& t) {
    Orbit orbit;
    if (!t.Has("center")) t.Bad("center", "(missing)", "an orbit needs its centre [x, y, z]");
    if (!t.Has("radius")) t.Bad("radius", "(missing)", "an orbit needs its radius");
    if (!t.Has("count")) t.Bad("count", "(missing)", "an orbit needs its number of views");
    orbit.center = t.Point("center", orbit.center);
    orbit.radius = t.Number("radius", orbit.radius);
    if (!(orbit.radius > 0.0 && orbit.radius <= kMaxSceneCoordinate))
        t.Bad("radius", fmt::format("{}", orbit.radius), "must be positive");
    orbit.elevation = t.Number("elevation", orbit.elevation);
    if (!(std::abs(orbit.elevation) < 90.0)) t.Bad("elevation", fmt::format("{}", orbit.elevation), "must be within +-90 degrees");
    orbit.startAngle = t.Number("start", orbit.startAngle);
    orbit.endAngle = t.Number("end", orbit.endAngle);
    orbit.count = int(t.Integer("count", 1, 1, kMaxItems));
    orbit.up = t.Point("up", orbit.up);
    t.Finish();
    return orbit;
}

void ReadPath(TableReader& t, SceneSpec& scene) {
    std::string interpolation = t.String("interpolation", "linear");
    if (interpolation == "linear") scene.interpolation = PathInterpolation::Linear;
    else if (interpolation == "catmull_rom") scene.interpolation = PathInterpolation::CatmullRom;
    else t.Bad("interpolation", interpolation, "expected \"linear\" or \"catmull_rom\"");
    scene.pathFrames = int(t.Integer("frames", 0, 1, kMaxItems));
    const toml::node* keys = t.Take("keys");
    const toml::array* array = keys ? keys->as_array() : nullptr;
    if (!array) t.Bad("keys", keys ? TableReader::Text(*keys) : "(missing)", "expected [[...keys]] tables");
    if (array->empty()) t.Bad("keys", "[]", "the camera path is empty: give at least one key");
    for (std::size_t i = 0; i < array->size(); ++i) {
        const std::string key = t.Key(fmt::format("keys[{}]", i));
        const toml::table* table = (*array)[i].as_table();
        if (!table) BadValue(t.Where(), key, "?", "expected a table");
        TableReader k(*table, t.Where(), key);
        CameraKey camera;
        if (!k.Has("position") || !k.Has("target")) k.Bad("position", "(missing)", "a key needs position and target");
        camera.time = k.Number("time", double(i));
        camera.position = k.Point("position", camera.position);
        camera.target = k.Point("target", camera.target);
        camera.up = k.Point("up", camera.up);
        if (k.Has("fov_y")) {
            camera.fovY = k.Number("fov_y", 40.0);
            if (!(*camera.fovY > 0.0 && *camera.fovY < 180.0))
                k.Bad("fov_y", fmt::format("{}", *camera.fovY), "must be between 0 and 180 degrees");
        }
        k.Finish();
        if (!scene.path.empty() && !(camera.time > scene.path.back().time))
            BadValue(t.Where(), key + ".time", fmt::format("{}", camera.time), "key times must increase");
        scene.path.push_back(camera);
    }
    t.Finish();
}

void ReadAnimation(TableReader& t, SceneSpec& scene, double fps) {
    if (scene.file.empty()) t.Bad("animation", "(demo scene)", "the demo scene has no animation");
    const std::vector<SceneAnimation> animations = ListAnimations(scene.file);
    if (animations.empty()) BadValue(t.Where(), t.Key("name"), scene.file, "the scene file has no animation");
    if (t.Has("name")) {
        const std::string name = t.String("name", "");
        auto found = std::find_if(animations.begin(), animations.end(), [&](const SceneAnimation& a) { return a.name == name; });
        if (found == animations.end()) t.Bad("name", name, fmt::format("no animation of that name in {}", scene.file));
        scene.animation = int(found - animations.begin());
    }
    scene.animation = int(t.Integer("index", std::max(scene.animation, 0), 0, int64_t(animations.size()) - 1));
    scene.animationStart = t.Number("start", 0.0);
    if (scene.animationStart < 0.0) t.Bad("start", fmt::format("{}", scene.animationStart), "must be zero or positive");
    const double duration = animations[std::size_t(scene.animation)].durationSeconds;
    // Default: every video frame of the animation, its last key included.
    const int whole = int(std::floor(std::max(0.0, duration - scene.animationStart) * fps + 1e-9)) + 1;
    scene.animationFrames = int(t.Integer("frames", whole, 1, kMaxItems));
    t.Finish();
}

SceneSpec ReadScene(const toml::table& table, const std::string& where, const std::string& key, const Config& config,
                    double fps) {
    TableReader t(table, where, key);
    SceneSpec scene;
    const bool demo = t.Bool("demo", false);
    if (demo == t.Has("file")) t.Bad("file", demo ? "(and demo = true)" : "(missing)", "give a scene file or demo = true");
    if (!demo) {
        std::string file = t.String("file", "");
        fs::path path(file);
        if (path.is_relative() && !config.BaseDirectory().empty()) path = fs::path(config.BaseDirectory()) / path;
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) t.Bad("file", file, "no such scene file");
        scene.file = fs::absolute(path).lexically_normal().string();
    }
    scene.name = t.String("name", demo ? "demo" : fs::path(scene.file).stem().string());
    if (!ValidName(scene.name))
        t.Bad("name", scene.name, "use letters, digits, '-', '_' and '.' (64 at most, not starting with '.')");
    scene.subframes = int(t.Integer("subframes", 0, 1, 100000));
    if (const toml::table* orbit = t.Table("orbit")) {
        TableReader o(*orbit, where, t.Key("orbit"));
        scene.orbit = ReadOrbit(o);
    }
    if (const toml::table* path = t.Table("path")) {
        TableReader p(*path, where, t.Key("path"));
        ReadPath(p, scene);
    }
    if (scene.orbit && !scene.path.empty()) t.Bad("orbit", "(and path)", "give an orbit or a camera path, not both");
    if (const toml::table* animation = t.Table("animation")) {
        TableReader a(*animation, where, t.Key("animation"));
        ReadAnimation(a, scene, fps);
    }
    t.Finish();
    return scene;
}

// The number of views of a scene, and the check that camera and animation agree.
int ViewCount(const SceneSpec& scene, const std::string& where, const std::string& key, double fps) {
    int pathFrames = 0;
    if (!scene.path.empty())
        pathFrames = scene.pathFrames > 0
                         ? scene.pathFrames
                         : int(std::floor((scene.path.back().time - scene.path.front().time) * fps + 1e-9)) + 1;
    const int cameraViews = scene.orbit ? scene.orbit->count : pathFrames;
    if (scene.animation >= 0) {
        if (cameraViews > 0 && cameraViews != scene.animationFrames)
            BadValue(where, key + (scene.orbit ? ".orbit.count" : ".path.frames"), fmt::format("{}", cameraViews),
                     fmt::format("the animation has {} frames: give the same number of views", scene.animationFrames));
        return scene.animationFrames;
    }
    return cameraViews > 0 ? cameraViews : 1;  // no views given: the scene's own camera, once
}

int Digits(int count) {
    int digits = 1;
    for (int n = count - 1; n >= 10; n /= 10) ++digits;
    return digits;
}

void ReadOutputs(Config& config, BatchOutputs& out) {
    out.phase = config.GetBool("batch.output.phase", out.phase);
    out.packedRgb = config.GetBool("batch.output.packed_rgb", out.packedRgb);
    out.channelPower = config.GetBool("batch.output.channel_power", out.channelPower);
    out.fields = config.GetBool("batch.output.fields", out.fields);
    out.config = config.GetBool("batch.output.config", out.config);
    for (const std::string& format : config.GetStrings("batch.output.pinhole", {})) {
        if (format == "exr") out.pinholeExr = true;
        else if (format == "npy") out.pinholeNpy = true;
        else BadValue(config.Where("batch.output.pinhole"), "batch.output.pinhole", format, "expected \"exr\" and/or \"npy\"");
    }
    out.focus = config.GetDoubles("batch.output.focus", {});
    for (double z : out.focus)
        if (!(std::isfinite(z) && std::abs(z) <= 10.0))
            BadValue(config.Where("batch.output.focus"), "batch.output.focus", fmt::format("{}", z),
                     "focus distances are metres from the SLM, within +-10");
    std::vector<std::string> formats = config.GetStrings("batch.output.reconstruction", {"png"});
    out.reconstructionPng = out.reconstructionExr = out.reconstructionNpy = false;
    for (const std::string& format : formats) {
        if (format == "png") out.reconstructionPng = true;
        else if (format == "exr") out.reconstructionExr = true;
        else if (format == "npy") out.reconstructionNpy = true;
        else BadValue(config.Where("batch.output.reconstruction"), "batch.output.reconstruction", format,
                      "expected \"png\", \"exr\" and/or \"npy\"");
    }
    if (!out.focus.empty() && formats.empty())
        BadValue(config.Where("batch.output.reconstruction"), "batch.output.reconstruction", "[]",
                 "batch.output.focus asks for reconstructions: name a format");
    if (!out.phase && !out.packedRgb && !out.fields && out.focus.empty() && !out.pinholeExr && !out.pinholeNpy)
        BadValue(config.Where("batch.output.phase"), "batch.output", "(nothing)", "every output is switched off");
}

}  // namespace

uint64_t ItemSeed(uint64_t baseSeed, const std::string& itemName) {
    // FNV-1a of the name, then SplitMix64's finaliser over it and the base seed.
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : itemName) h = (h ^ c) * 1099511628211ull;
    uint64_t z = h ^ (baseSeed + 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    // Below 10^18: 18 digits, which the manifest's JSON reads back as an exact integer.
    return z % 1000000000000000000ull;
}

BatchJob LoadBatchJob(const std::string& path, const std::vector<std::string>& sets) {
    Config config = Config::FromFile(path);
    for (const std::string& s : sets) config.Set(s);
    BatchJob job;
    job.source = path;
    if (config.Has("scene.file"))
        BadValue(config.Where("scene.file"), "scene.file", config.GetString("scene.file", ""),
                 "a job names its scenes in [[batch.scenes]]");
    job.base = ParseRunOptions(config);
    const std::string seeds = config.GetString("batch.seeds", "per_item");
    if (seeds == "per_item") job.seeds = SeedRule::PerItem;
    else if (seeds == "same") job.seeds = SeedRule::Same;
    else BadValue(config.Where("batch.seeds"), "batch.seeds", seeds, "expected \"per_item\" or \"same\"");
    job.fps = config.GetDouble("batch.fps", job.fps);
    if (!(job.fps > 0.0 && job.fps <= 1e4)) BadValue(config.Where("batch.fps"), "batch.fps", fmt::format("{}", job.fps), "must be above 0 and at most 10000");
    ReadOutputs(config, job.outputs);

    const toml::node* scenesNode = config.GetNode("batch.scenes");
    const toml::array* scenes = scenesNode ? scenesNode->as_array() : nullptr;
    if (!scenes || scenes->empty())
        BadValue(config.Where("batch.scenes"), "batch.scenes", scenesNode ? "[]" : "(missing)",
                 "a job needs at least one [[batch.scenes]] entry");
    config.CheckAllRead();

    std::set<std::string> names;
    for (std::size_t s = 0; s < scenes->size(); ++s) {
        const std::string key = fmt::format("batch.scenes[{}]", s);
        const toml::table* table = (*scenes)[s].as_table();
        if (!table) BadValue(config.Source(), key, "?", "expected a table [[batch.scenes]]");
        SceneSpec scene = ReadScene(*table, config.Source(), key, config, job.fps);
        if (!names.insert(scene.name).second)
            BadValue(config.Source(), key + ".name", scene.name, "two scenes have this name");
        const int views = ViewCount(scene, config.Source(), key, job.fps);
        if (job.items.size() + std::size_t(views) > std::size_t(kMaxItems))
            BadValue(config.Source(), key, fmt::format("{} views", views), fmt::format("a job has at most {} items", kMaxItems));
        const int digits = std::max(4, Digits(views));
        const double start = scene.animation >= 0 ? scene.animationStart : scene.path.empty() ? 0.0 : scene.path.front().time;
        for (int v = 0; v < views; ++v) {
            BatchItem item;
            item.index = int(job.items.size());
            item.scene = scene.name;
            item.view = v;
            item.name = fmt::format("{}_{:0{}d}", scene.name, v, digits);
            item.time = start + v / job.fps;
            item.animation = scene.animation;
            if (scene.orbit) item.camera = OrbitView(*scene.orbit, v);
            else if (!scene.path.empty()) item.camera = SampleCameraPath(scene.path, scene.interpolation, item.time);
            item.options = job.base;
            item.options.scene.file = scene.file;
            if (scene.subframes > 0) item.options.render.frames = scene.subframes;
            if (job.seeds == SeedRule::PerItem) item.options.render.seed = ItemSeed(job.base.render.seed, item.name);
            if (item.camera) {
                SceneOptions& so = item.options.scene;
                so.hasCamera = true;
                so.cameraPosition = {item.camera->position.x, item.camera->position.y, item.camera->position.z};
                so.cameraTarget = {item.camera->target.x, item.camera->target.y, item.camera->target.z};
                so.cameraUp = {item.camera->up.x, item.camera->up.y, item.camera->up.z};
                if (item.camera->fovY) so.fovY = *item.camera->fovY;
            }
            job.items.push_back(std::move(item));
        }
    }
    return job;
}

}  // namespace holo
