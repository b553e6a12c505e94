// The Python module holo._holo (docs/python.md), over the same library functions as the CLI so
// that the same configuration gives the same bytes. Conventions:
//  - Arrays out are C-contiguous NumPy arrays that own the C++ buffer they were computed in
//    (no copy); arrays in are read in place when their dtype and layout already match, converted
//    once otherwise.
//  - Every computation runs on a worker thread while the calling thread waits without the GIL
//    and checks for signals: Ctrl-C raises KeyboardInterrupt at once. The abandoned work then
//    finishes in the background (it owns all it touches) and its result is dropped; a
//    Renderer's next call waits for it.
//  - Bad input raises holo.Error (a ValueError) with the CLI's one-line message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <holo/holo.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "holo/core/options.h"
#include "holo/encode/lut.h"
#include "holo/encode/phase.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/io/hologram_ply.h"
#include "holo/metrics/flip.h"
#include "holo/metrics/quality.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/point_cloud_field.h"
#include "holo/pipeline/sources.h"
#include "holo/project/pipeline.h"
#include "holo/project/project.h"
#include "holo/propagate/asm.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace py = pybind11;

namespace holo::python {

namespace {

// ---- Worker threads and interruptible waits ----

// Threads that run the module's computations, kept for reuse (a thread-local buffer of the
// pipeline stays warm across calls); one more starts when every thread is busy.
class Workers {
  public:
    void Run(std::function<void()> job) {
        std::lock_guard lock(mutex_);
        jobs_.push_back(std::move(job));
        if (idle_ < jobs_.size()) {
            threads_.emplace_back([this] { Loop(); });
            ++idle_;
        }
        wake_.notify_one();
    }
    // Lets running jobs finish, then joins every thread (at interpreter exit).
    void Shutdown() {
        {
            std::lock_guard lock(mutex_);
            stop_ = true;
        }
        wake_.notify_all();
        for (std::thread& t : threads_) t.join();
        threads_.clear();
    }

  private:
    void Loop() {
        std::unique_lock lock(mutex_);
        for (;;) {
            wake_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
            if (jobs_.empty()) return;
            std::function<void()> job = std::move(jobs_.front());
            jobs_.pop_front();
            --idle_;
            lock.unlock();
            job();
            lock.lock();
            ++idle_;
        }
    }
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<std::function<void()>> jobs_;
    std::vector<std::thread> threads_;
    std::size_t idle_ = 0;
    bool stop_ = false;
};

Workers& TheWorkers() {
    static Workers* workers = new Workers();  // never destroyed: joined at exit instead
    return *workers;
}

// Runs `work` on a worker without the GIL; Ctrl-C (any pending signal whose handler raises)
// interrupts the wait. Exceptions of `work` come back here.
template <typename Work>
auto Interruptible(Work work) -> decltype(work()) {
    using Result = decltype(work());
    auto task = std::make_shared<std::packaged_task<Result()>>(std::move(work));
    std::future<Result> done = task->get_future();
    TheWorkers().Run([task] { (*task)(); });
    {
        py::gil_scoped_release release;
        while (done.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready) {
            py::gil_scoped_acquire acquire;
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
    }
    return done.get();
}

// ---- Arrays ----

// A NumPy array over a C++ container that it takes over: freed when the array is.
template <typename T, typename Owner>
py::array Adopt(Owner&& owner, T* (*data)(Owner&), std::vector<py::ssize_t> shape) {
    auto* heap = new Owner(std::move(owner));
    py::capsule free(heap, [](void* p) { delete static_cast<Owner*>(p); });
    return py::array_t<T>(shape, data(*heap), free);
}

py::array AdoptPlane(ComplexPlane&& plane) {
    const py::ssize_t h = plane.height, w = plane.width;
    return Adopt<std::complex<float>>(std::move(plane), +[](ComplexPlane& p) { return p.data.data(); }, {h, w});
}

template <typename T, typename Allocator>
py::array AdoptVector(std::vector<T, Allocator>&& values, std::vector<py::ssize_t> shape) {
    using Vector = std::vector<T, Allocator>;
    return Adopt<T>(std::move(values), +[](Vector& v) { return v.data(); }, std::move(shape));
}

// `what`: "ARG: reason" prefix for messages, e.g. "point_field: x".
[[noreturn]] void BadArray(const std::string& what, const std::string& reason) { ThrowInput("{}: {}", what, reason); }

std::string ShapeText(const py::array& a) {
    std::string text = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) text += fmt::format("{}{}", i ? ", " : "", a.shape(i));
    return text + (a.ndim() == 1 ? ",)" : ")");
}

// Any array-like of real numbers (bool, integer or float dtype) as C-contiguous `T`, in place
// when it already is; complex, object and string arrays are refused.
template <typename T>
py::array_t<T, py::array::c_style> RealArray(const py::handle& object, const std::string& what) {
    py::array any = py::array::ensure(object);
    if (!any) BadArray(what, "expected an array of numbers");
    const char kind = any.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
        BadArray(what, fmt::format("dtype {} is not real numbers (float or integer)", std::string(py::str(any.dtype()))));
    auto out = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(any);
    if (!out) throw py::error_already_set();
    return out;
}

py::array_t<std::complex<float>, py::array::c_style> ComplexArray(const py::handle& object, const std::string& what) {
    py::array any = py::array::ensure(object);
    if (!any) BadArray(what, "expected an array of numbers");
    const char kind = any.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'c')
        BadArray(what, fmt::format("dtype {} is not numbers (complex, float or integer)", std::string(py::str(any.dtype()))));
    auto out = py::array_t<std::complex<float>, py::array::c_style | py::array::forcecast>::ensure(any);
    if (!out) throw py::error_already_set();
    return out;
}

void RequireNdim(const py::array& a, std::initializer_list<int> ndims, const std::string& what, const char* expected) {
    for (int n : ndims)
        if (a.ndim() == n) return;
    BadArray(what, fmt::format("shape {}: expected {}", ShapeText(a), expected));
}

template <typename T>
void RequireFinite(const T* data, std::size_t count, const std::string& what) {
    for (std::size_t i = 0; i < count; ++i) {
        if constexpr (std::is_same_v<T, std::complex<float>>) {
            if (!std::isfinite(data[i].real()) || !std::isfinite(data[i].imag()))
                BadArray(what, fmt::format("element {} is not finite", i));
        } else if (!std::isfinite(data[i])) {
            BadArray(what, fmt::format("element {} = {} is not finite", i, double(data[i])));
        }
    }
}

ComplexPlane ToComplexPlane(const py::handle& object, const std::string& what) {
    auto a = ComplexArray(object, what);
    RequireNdim(a, {2}, what, "a 2-D (H, W) field");
    if (a.shape(0) < 1 || a.shape(1) < 1) BadArray(what, fmt::format("shape {} is empty", ShapeText(a)));
    RequireFinite(a.data(), std::size_t(a.size()), what);
    ComplexPlane plane(int(a.shape(1)), int(a.shape(0)));
    std::copy(a.data(), a.data() + a.size(), plane.data.begin());
    return plane;
}

// An (H, W) or (H, W, C) image as C planes (holo's metrics compare planes).
std::vector<RealPlane> ToPlanes(const py::handle& object, const std::string& what) {
    auto a = RealArray<float>(object, what);
    RequireNdim(a, {2, 3}, what, "an (H, W) or (H, W, C) image");
    const int h = int(a.shape(0)), w = int(a.shape(1)), channels = a.ndim() == 3 ? int(a.shape(2)) : 1;
    if (h < 1 || w < 1 || channels < 1) BadArray(what, fmt::format("shape {} is empty", ShapeText(a)));
    RequireFinite(a.data(), std::size_t(a.size()), what);
    std::vector<RealPlane> planes(channels, RealPlane(w, h));
    const float* src = a.data();
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i)
        for (int c = 0; c < channels; ++c) planes[c].data[i] = src[i * channels + c];
    return planes;
}

// ---- Configuration ----

// A Python value as the TOML text of a --set value.
std::string TomlValue(const py::handle& value, const std::string& key) {
    if (py::isinstance<py::bool_>(value) || py::isinstance(value, py::module_::import("numpy").attr("bool_")))
        return value.cast<bool>() ? "true" : "false";
    if (py::isinstance<py::str>(value)) return TomlQuote(value.cast<std::string>());
    if (py::isinstance<py::array>(value)) return TomlValue(value.attr("tolist")(), key);  // NumPy: as a list
    if (py::hasattr(value, "__index__")) {
        PyObject* integer = PyNumber_Index(value.ptr());
        if (!integer) throw py::error_already_set();
        return std::string(py::str(py::reinterpret_steal<py::object>(integer)));
    }
    if (py::isinstance<py::float_>(value) || py::hasattr(value, "__float__")) {
        const double v = value.cast<double>();
        if (std::isnan(v)) return "nan";
        if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
        return fmt::format("{:.17g}", v).find_first_of(".en") == std::string::npos ? fmt::format("{:.17g}.0", v)
                                                                                 : fmt::format("{:.17g}", v);
    }
    if (py::isinstance<py::sequence>(value)) {
        std::string text = "[";
        bool first = true;
        for (const py::handle item : value.cast<py::sequence>()) {
            text += (first ? "" : ", ") + TomlValue(item, key);
            first = false;
        }
        return text + "]";
    }
    ThrowInput("{} = {}: expected a number, a boolean, a string or a list", key, std::string(py::repr(value)));
}

struct RunConfig {
    std::string file;                   // TOML file, or empty
    std::vector<std::string> settings;  // "key=value", applied after the file, in order
    RunOptions options;

    // Parses as the CLI does (file, then --set in order), strict about unknown keys.
    void Parse() {
        Config config = file.empty() ? Config() : Config::FromFile(file);
        for (const std::string& s : settings) config.Set(s);
        options = ParseRunOptions(config);
        config.CheckAllRead();
    }
    static std::vector<std::string> Assignments(const py::object& overrides) {
        std::vector<std::string> out;
        if (overrides.is_none()) return out;
        if (!py::isinstance<py::dict>(overrides))
            ThrowInput("Config: expected a dict of dotted keys ({{'slm.width': 960}}), got {}",
                       std::string(py::str(overrides.get_type().attr("__name__"))));
        for (auto [key, value] : overrides.cast<py::dict>()) {
            if (!py::isinstance<py::str>(key)) ThrowInput("Config: key {} is not a string", std::string(py::repr(key)));
            const std::string name = key.cast<std::string>();
            if (name.empty() || name.find('=') != std::string::npos)
                ThrowInput("Config: '{}' is not a dotted key (table.key)", name);
            out.push_back(name + "=" + TomlValue(value, name));
        }
        return out;
    }
    static RunConfig Make(std::string file, const py::object& overrides) {
        RunConfig config;
        config.file = std::move(file);
        config.settings = Assignments(overrides);
        config.Parse();
        return config;
    }
};

// The config argument of the functions: a holo.Config, a dict of keys, or None (defaults).
RunConfig ConfigArg(const py::object& object) {
    if (object.is_none()) return RunConfig::Make("", py::none());
    if (py::isinstance<RunConfig>(object)) return object.cast<RunConfig>();
    return RunConfig::Make("", object);
}

py::object ResolvedTable(const RunConfig& config) {
    return py::module_::import("tomllib").attr("loads")(ToToml(config.options));
}

int ChannelArg(const py::handle& channel, const std::string& what) {
    if (py::isinstance<py::str>(channel)) return ParseChannel(channel.cast<std::string>(), what);
    if (py::hasattr(channel, "__index__")) return ParseChannel(std::string(py::str(channel)), what);
    ThrowInput("{} = {}: expected r, g, b or 0, 1, 2", what, std::string(py::repr(channel)));
}

Lut LutArg(const py::object& lut, const std::string& what) {
    if (lut.is_none()) return Lut::Linear();
    if (py::isinstance<py::str>(lut) || py::hasattr(lut, "__fspath__"))
        return Lut::FromFile(py::str(py::module_::import("os").attr("fspath")(lut)).cast<std::string>());
    auto phases = RealArray<double>(lut, what);
    return Lut::FromPhases(std::span<const double>(phases.data(), std::size_t(phases.size())), what);
}

std::optional<Pupil> PupilArg(const py::object& pupil) {
    if (pupil.is_none()) return std::nullopt;
    auto v = RealArray<double>(pupil, "pupil");
    if (v.ndim() != 1 || v.size() != 3) ThrowInput("pupil: expected (x, y, radius) in units of 1/(2p), got shape {}", ShapeText(v));
    if (!std::isfinite(v.at(0)) || !std::isfinite(v.at(1)) || !(v.at(2) > 0.0) || !std::isfinite(v.at(2)))
        ThrowInput("pupil = ({}, {}, {}): expected finite x, y and a positive radius", v.at(0), v.at(1), v.at(2));
    return Pupil{v.at(0), v.at(1), v.at(2)};
}

Padding PaddingArg(const std::string& padding) {
    if (padding == "linear") return Padding::Linear;
    if (padding == "guard") return Padding::Guard;
    if (padding == "2x") return Padding::Double;
    ThrowInput("padding = {}: expected linear, guard or 2x", padding);
}

// ---- Renderer ----

// holo::Renderer (the public API) behind a mutex, with the phase buffers it renders into.
struct RendererState {
    std::mutex mutex;
    std::unique_ptr<holo::Renderer> renderer;
    FrameTimings timings;
    std::array<double, kChannels> energy{};
};

class PyRenderer {
    std::shared_ptr<RendererState> state_;

    template <typename F>
    void Call(F f) {
        auto state = state_;
        Interruptible([state, f] {
            std::lock_guard lock(state->mutex);
            f(*state->renderer);
            return 0;
        });
    }
    // Reads without a worker (no computation), waiting for a running call without the GIL.
    template <typename F>
    auto Query(F f) {
        py::gil_scoped_release release;
        std::lock_guard lock(state_->mutex);
        return f(*state_->renderer);
    }
    template <typename F>
    py::array Phases(F f) {
        auto state = state_;
        std::vector<uint8_t> levels = Interruptible([state, f] {
            std::lock_guard lock(state->mutex);
            const std::size_t plane = std::size_t(state->renderer->Width()) * state->renderer->Height();
            std::vector<uint8_t> out(kChannels * plane);
            f(*state->renderer, PhaseBuffers{{out.data(), out.data() + plane, out.data() + 2 * plane}, 0});
            return out;
        });
        const py::ssize_t h = Height(), w = Width();
        return AdoptVector(std::move(levels), {kChannels, h, w});
    }

  public:
    explicit PyRenderer(const RunConfig& config) : state_(std::make_shared<RendererState>()) {
        auto state = state_;
        Interruptible([state, config] {
            std::lock_guard lock(state->mutex);
            state->renderer = std::make_unique<holo::Renderer>(config.settings, config.file);
            return 0;
        });
    }
    void LoadScene(const py::object& path) {
        const std::string file = path.is_none() ? "" : py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
        // The library loads the scene with the next frame; a missing file is refused now, with the
        // loader's message, and the renderer keeps its scene.
        if (!file.empty() && !py::module_::import("os").attr("path").attr("isfile")(file).cast<bool>())
            ThrowInput("{}: no such scene file", file);
        Call([file](holo::Renderer& r) { r.LoadScene(file); });
    }
    void SetCamera(std::array<double, 3> position, std::array<double, 3> target, std::array<double, 3> up, double fovY) {
        Call([=](holo::Renderer& r) { r.SetCamera(position, target, up, fovY); });
    }
    void Set(const py::dict& overrides) {
        for (const std::string& assignment : RunConfig::Assignments(overrides))
            Call([assignment](holo::Renderer& r) { r.Set(assignment); });
    }
    py::array RenderFrame(int frame) {
        return Phases([frame](holo::Renderer& r, const PhaseBuffers& out) { r.RenderFrame(frame, out); });
    }
    py::array Refine() {
        return Phases([](holo::Renderer& r, const PhaseBuffers& out) { r.Refine(out); });
    }
    void ResetAccumulation() {
        Call([](holo::Renderer& r) { r.ResetAccumulation(); });
    }
    int Width() { return Query([](holo::Renderer& r) { return r.Width(); }); }
    int Height() { return Query([](holo::Renderer& r) { return r.Height(); }); }
    int AccumulatedBatches() { return Query([](holo::Renderer& r) { return r.AccumulatedBatches(); }); }
    std::size_t RequiredBytes() { return Query([](holo::Renderer& r) { return r.RequiredBytes(); }); }
    FrameTimings Timings() { return Query([](holo::Renderer& r) { return r.LastTimings(); }); }
    std::array<double, kChannels> Energy() { return Query([](holo::Renderer& r) { return r.LastChannelEnergy(); }); }
    // For bench/python_bench.py: the same frames rendered by holo::Renderer::RenderFrame called
    // straight from C++ (no NumPy array, no Python between frames), timed around each call, on
    // the worker thread that render_frame uses (so that both run in the same oneTBB arena).
    std::vector<double> TimeDirect(const std::vector<int>& frames) {
        auto state = state_;
        return Interruptible([state, frames] {
            std::lock_guard lock(state->mutex);
            holo::Renderer& r = *state->renderer;
            const std::size_t plane = std::size_t(r.Width()) * r.Height();
            std::vector<uint8_t> out(kChannels * plane);
            std::vector<double> ms;
            for (int frame : frames) {
                const auto start = std::chrono::steady_clock::now();
                r.RenderFrame(frame, PhaseBuffers{{out.data(), out.data() + plane, out.data() + 2 * plane}, 0});
                ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
            }
            return ms;
        });
    }

};

// ---- Functions ----

py::array PointField(const py::object& x, const py::object& y, const py::object& z, const py::object& amplitude,
                     const py::object& phase, const py::object& channel, const py::object& configArg, bool propagate) {
    const RunConfig config = ConfigArg(configArg);
    const RunOptions& options = config.options;
    std::array<py::array_t<double, py::array::c_style>, 5> columns;
    const char* names[] = {"x", "y", "z", "amplitude", "phase"};
    const py::object* objects[] = {&x, &y, &z, &amplitude, &phase};
    for (int k = 0; k < 5; ++k) {
        columns[k] = RealArray<double>(*objects[k], fmt::format("point_field: {}", names[k]));
        if (columns[k].ndim() != 1)
            BadArray(fmt::format("point_field: {}", names[k]), fmt::format("shape {}: expected one value per point (N,)", ShapeText(columns[k])));
    }
    const std::size_t n = std::size_t(columns[0].size());
    // channel: one for all points (r, g, b, 0, 1, 2): the (H, W) field of that laser; or one per
    // point: the (3, H, W) fields of the three channels, each of its own points.
    std::vector<double> channels;
    bool perPoint = false;
    int single = 0;
    if (py::isinstance<py::str>(channel) || (py::hasattr(channel, "__index__") && !py::isinstance<py::array>(channel))) {
        single = ChannelArg(channel, "point_field: channel");
        channels.assign(n, double(single));
    } else {
        auto c = RealArray<double>(channel, "point_field: channel");
        if (c.ndim() != 1) BadArray("point_field: channel", fmt::format("shape {}: expected one value per point (N,)", ShapeText(c)));
        channels.assign(c.data(), c.data() + c.size());
        perPoint = true;
    }
    auto span = [](const py::array_t<double, py::array::c_style>& a) {
        return std::span<const double>(a.data(), std::size_t(a.size()));
    };
    CheckFieldMemory(options, double(n) * 64.0);
    auto points = std::make_shared<HologramPoints>(HologramPointsFromColumns(
        {span(columns[0]), span(columns[1]), span(columns[2]), span(columns[3]), span(columns[4]), channels},
        options.hologram.wrpDistance, "point_field: point"));
    if (!perPoint) {
        ComplexPlane field = Interruptible([points, single, options, propagate] {
            return PointCloudField(*points, single, options, propagate);
        });
        return AdoptPlane(std::move(field));
    }
    std::vector<Complex> fields = Interruptible([points, options, propagate] {
        const std::size_t plane = std::size_t(options.slm.width) * options.slm.height;
        std::vector<Complex> out(kChannels * plane);
        for (int c = 0; c < kChannels; ++c) {
            ComplexPlane field = PointCloudField(*points, c, options, propagate);
            std::copy(field.data.begin(), field.data.end(), out.begin() + std::ptrdiff_t(c * plane));
        }
        return out;
    });
    return AdoptVector(std::move(fields), {kChannels, options.slm.height, options.slm.width});
}

py::array Propagate(const py::object& fieldArg, double z, double wavelength, double pitch, const std::string& padding,
                    const py::object& pupilArg) {
    auto field = std::make_shared<ComplexPlane>(ToComplexPlane(fieldArg, "propagate: field"));
    if (!std::isfinite(z)) ThrowInput("propagate: z = {}: not finite", z);
    if (!(pitch > 0.0) || !std::isfinite(pitch)) ThrowInput("propagate: pitch = {}: expected metres > 0", pitch);
    if (!(wavelength > 0.0) || !(wavelength < 2.0 * pitch))
        ThrowInput("propagate: wavelength = {}: expected metres in (0, 2 pitch) (pitch = {})", wavelength, pitch);
    const Padding pad = PaddingArg(padding);
    const std::optional<Pupil> pupil = PupilArg(pupilArg);
    ComplexPlane out = Interruptible([field, z, wavelength, pitch, pad, pupil] {
        return SharedPropagator().Propagate(*field, wavelength, z, pitch, pad, field->width, field->height,
                                            pupil ? &*pupil : nullptr);
    });
    return AdoptPlane(std::move(out));
}

py::array EncodePhaseArray(const py::object& fieldArg, const py::object& lutArg) {
    auto field = std::make_shared<ComplexPlane>(ToComplexPlane(fieldArg, "encode_phase: field"));
    auto lut = std::make_shared<Lut>(LutArg(lutArg, "encode_phase: lut"));
    std::vector<uint8_t> levels = Interruptible([field, lut] { return EncodePhase(*field, *lut); });
    return AdoptVector(std::move(levels), {field->height, field->width});
}

py::array DecodePhaseArray(const py::object& levelsArg, const py::object& lutArg) {
    py::array any = py::array::ensure(levelsArg);
    if (!any || any.dtype().kind() != 'u' || any.dtype().itemsize() != 1)
        BadArray("decode_phase: levels", "expected a uint8 (H, W) phase map");
    auto levels = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
    RequireNdim(levels, {2}, "decode_phase: levels", "a 2-D (H, W) phase map");
    const Lut lut = LutArg(lutArg, "decode_phase: lut");
    RealPlane phase = DecodePhase(std::span<const uint8_t>(levels.data(), std::size_t(levels.size())),
                                  int(levels.shape(1)), int(levels.shape(0)), lut);
    const py::ssize_t h = phase.height, w = phase.width;
    return Adopt<float>(std::move(phase), +[](RealPlane& p) { return p.data.data(); }, {h, w});
}

py::array ReconstructArray(const py::object& mapsArg, const py::object& focusArg, const py::object& pupilArg,
                           const py::object& configArg, const py::object& powerArg) {
    py::array any = py::array::ensure(mapsArg);
    if (!any || any.dtype().kind() != 'u' || any.dtype().itemsize() != 1)
        BadArray("reconstruct: phase_maps", "expected uint8 phase maps, (3, H, W) or (F, 3, H, W)");
    auto maps = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
    RequireNdim(maps, {3, 4}, "reconstruct: phase_maps", "(3, H, W) or (F, 3, H, W)");
    const py::ssize_t frames = maps.ndim() == 4 ? maps.shape(0) : 1;
    const py::ssize_t channels = maps.shape(maps.ndim() - 3), h = maps.shape(maps.ndim() - 2),
                      w = maps.shape(maps.ndim() - 1);
    if (channels != kChannels || frames < 1 || h < 1 || w < 1)
        BadArray("reconstruct: phase_maps", fmt::format("shape {}: expected (3, H, W) or (F, 3, H, W)", ShapeText(maps)));
    // The SLM: the config's (its size must match the maps, as for holo reconstruct), or the
    // defaults at the maps' size.
    RunConfig config = configArg.is_none() ? RunConfig::Make("", py::dict(py::arg("slm.width") = w, py::arg("slm.height") = h))
                                          : ConfigArg(configArg);
    const RunOptions& options = config.options;
    if (options.slm.width != w || options.slm.height != h)
        ThrowInput("reconstruct: phase_maps: {} x {} pixels, the SLM has {} x {}", w, h, options.slm.width,
                   options.slm.height);
    auto stack = std::make_shared<ChannelFrames>();
    for (int c = 0; c < kChannels; ++c) {
        const Lut lut = Lut::Load(options.encode.lutFiles[c]);
        for (py::ssize_t f = 0; f < frames; ++f) {
            const uint8_t* levels = maps.data() + (f * kChannels + c) * h * w;
            (*stack)[c].push_back(DecodePhase(std::span<const uint8_t>(levels, std::size_t(h * w)), int(w), int(h), lut));
        }
    }
    ReconstructOptions reconstruct;
    reconstruct.padding = options.propagate.padding;
    reconstruct.pupil = PupilArg(pupilArg);
    auto focus = RealArray<double>(focusArg, "reconstruct: focus");
    const bool manyFocus = focus.ndim() == 1;  // a list of distances: (K, H, W, 3)
    if (focus.ndim() > 1 || focus.size() < 1) BadArray("reconstruct: focus", "expected a distance or a list of distances (metres)");
    for (py::ssize_t k = 0; k < focus.size(); ++k) {
        const double z = focus.data()[k];
        if (!std::isfinite(z)) ThrowInput("reconstruct: focus = {}: expected a finite distance in metres", z);
        reconstruct.focus.push_back(z);
    }
    if (!powerArg.is_none()) {
        // power[c] (one per channel, every frame) or power[f][c] (channel_power.json's "power").
        auto power = RealArray<double>(powerArg, "reconstruct: power");
        const bool perFrame = power.ndim() == 2;
        if (power.ndim() < 1 || power.ndim() > 2 || power.shape(power.ndim() - 1) != kChannels ||
            (perFrame && power.shape(0) != frames))
            BadArray("reconstruct: power", fmt::format("shape {}: expected (3,) or ({}, 3)", ShapeText(power), frames));
        RequireFinite(power.data(), std::size_t(power.size()), "reconstruct: power");
        for (int c = 0; c < kChannels; ++c)
            for (py::ssize_t f = 0; f < frames; ++f) {
                const double p = power.data()[perFrame ? f * kChannels + c : c];
                if (p < 0.0) ThrowInput("reconstruct: power[{}] = {}: must be >= 0", c, p);
                reconstruct.power[c].push_back(p);
            }
    }
    CheckMemoryNeed(EstimateReconstructBytes(options, std::size_t(frames) * kChannels, reconstruct.focus.size()),
                    fmt::format("reconstruct: {} phase maps of {} x {}, {} focus plane(s)", frames * kChannels, w, h,
                                reconstruct.focus.size()));
    const SlmSpec slm = options.slm;
    std::vector<float> images = Interruptible([stack, slm, reconstruct] {
        std::vector<RgbPlanes> planes = ReconstructFocalStack(*stack, slm, reconstruct);
        // (K, H, W, 3): channels last, as images are read and shown.
        const std::size_t pixels = std::size_t(slm.width) * slm.height;
        std::vector<float> out(planes.size() * pixels * kChannels);
        for (std::size_t k = 0; k < planes.size(); ++k)
            for (std::size_t i = 0; i < pixels; ++i)
                for (int c = 0; c < kChannels; ++c) out[(k * pixels + i) * kChannels + c] = planes[k].channel[c].data[i];
        return out;
    });
    if (!manyFocus) return AdoptVector(std::move(images), {h, w, kChannels});
    return AdoptVector(std::move(images), {py::ssize_t(reconstruct.focus.size()), h, w, kChannels});
}

py::array ChannelPowersArray(const py::object& energyArg) {
    auto energy = RealArray<double>(energyArg, "channel_powers: energy");
    if (energy.ndim() == 1 && energy.size() == kChannels) energy = energy.reshape({py::ssize_t(1), py::ssize_t(kChannels)});
    if (energy.ndim() != 2 || energy.shape(1) != kChannels)
        BadArray("channel_powers: energy", fmt::format("shape {}: expected (F, 3), one row per frame", ShapeText(energy)));
    RequireFinite(energy.data(), std::size_t(energy.size()), "channel_powers: energy");
    std::vector<std::array<double, kChannels>> rows(std::size_t(energy.shape(0)));
    for (std::size_t f = 0; f < rows.size(); ++f)
        for (int c = 0; c < kChannels; ++c) rows[f][c] = energy.data()[f * kChannels + c];
    ChannelPowers power = PowersFromEnergies(rows);
    std::vector<double> out(rows.size() * kChannels);
    for (std::size_t f = 0; f < rows.size(); ++f)
        for (int c = 0; c < kChannels; ++c) out[f * kChannels + c] = power[c][f];
    return AdoptVector(std::move(out), {py::ssize_t(rows.size()), kChannels});
}

py::dict Points(const py::object& configArg, int frame) {
    const RunConfig config = ConfigArg(configArg);
    const RunOptions options = config.options;
    if (frame < 0) ThrowInput("points: frame {} is negative", frame);
    CheckMemoryNeed(EstimatePointBytes(options), fmt::format("render.points = {}", options.render.points));
    auto points = std::make_shared<FramePoints>(Interruptible([options, frame] {
        PointPipeline pipeline(options);
        return pipeline.Frame(frame);
    }));
    // The columns of `holo points` (cmd_points.cpp), with its types.
    FramePoints& f = *points;
    std::vector<double> z(f.size());
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = HologramZ(options.hologram.wrpDistance, f.hologram.depth[i]);
    const py::ssize_t n = py::ssize_t(f.size());
    py::dict out;
    out["x"] = AdoptVector(std::move(f.hologram.x), {n});
    out["y"] = AdoptVector(std::move(f.hologram.y), {n});
    out["z"] = AdoptVector(std::move(z), {n});
    out["amplitude"] = AdoptVector(std::move(f.hologram.amplitude), {n});
    out["phase"] = AdoptVector(std::move(f.hologram.phase), {n});
    out["channel"] = AdoptVector(std::move(f.hologram.channel), {n});
    out["disk_radius"] = AdoptVector(std::move(f.diskRadius), {n});
    const char* scene[] = {"sx", "sy", "sz"};
    const char* radiance[] = {"red", "green", "blue"};
    for (int k = 0; k < 3; ++k) out[scene[k]] = AdoptVector(std::move(f.scene.position[k]), {n});
    for (int k = 0; k < 3; ++k) out[radiance[k]] = AdoptVector(std::move(f.scene.radiance[k]), {n});
    return out;
}

// Metrics: both images converted to planes, computed without the GIL.
template <typename F>
auto Metric(const py::object& image, const py::object& reference, const char* name, F f) {
    auto a = std::make_shared<std::vector<RealPlane>>(ToPlanes(image, fmt::format("{}: image", name)));
    auto b = std::make_shared<std::vector<RealPlane>>(ToPlanes(reference, fmt::format("{}: reference", name)));
    if (a->size() != b->size() || (*a)[0].width != (*b)[0].width || (*a)[0].height != (*b)[0].height)
        ThrowInput("{}: image is {} x {} x {}, reference {} x {} x {}", name, (*a)[0].height, (*a)[0].width, a->size(),
                   (*b)[0].height, (*b)[0].width, b->size());
    return Interruptible([a, b, f] { return f(*a, *b); });
}

void CheckFlipChannels(const py::object& image, const char* what) {
    py::array a = py::array::ensure(image);
    if (a && (a.ndim() != 3 || a.shape(2) != 3)) BadArray(what, fmt::format("shape {}: FLIP takes linear RGB (H, W, 3)", ShapeText(a)));
}

}  // namespace

}  // namespace holo::python

PYBIND11_MODULE(_holo, m) {
    using namespace holo;
    using namespace holo::python;
    m.doc() = "holo: phase-only holograms for spatial light modulators (docs/python.md)";
    m.attr("__version__") = HOLO_VERSION;

    // holo.Error is a ValueError: bad input (a key, a value, a file, an array).
    static py::exception<holo::Error> error(m, "Error", PyExc_ValueError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const InputError& e) {
            PyErr_SetString(error.ptr(), e.what());
        } catch (const holo::Error& e) {
            PyErr_SetString(error.ptr(), e.what());
        }
    });
    m.def("_shutdown", [] {
        py::gil_scoped_release release;
        TheWorkers().Shutdown();
    });

    py::class_<RunConfig>(m, "Config", R"(A run's configuration: the keys of docs/config.md, as holo's --set takes them.

Config({"slm.width": 960, "render.points": 20000}) applies the keys to the defaults;
Config.from_toml(path, overrides) reads a TOML file first. Unknown keys and impossible
values raise holo.Error with the CLI's message.)")
        .def(py::init([](const py::object& overrides) { return RunConfig::Make("", overrides); }),
             py::arg("overrides") = py::none())
        .def_static("from_toml", [](const py::object& path, const py::object& overrides) {
                return RunConfig::Make(py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>(), overrides);
            }, py::arg("path"), py::arg("overrides") = py::none(),
            "Reads a TOML file (as `holo CONFIG`), then applies `overrides` (as --set, in order).")
        .def("updated", [](const RunConfig& self, const py::object& overrides) {
                RunConfig out = self;
                for (std::string& s : RunConfig::Assignments(overrides)) out.settings.push_back(std::move(s));
                out.Parse();
                return out;
            }, py::arg("overrides"), "A copy with more keys applied after these.")
        .def("to_toml", [](const RunConfig& self) { return ToToml(self.options); },
             "The resolved configuration as TOML (what holo render writes as holo.toml).")
        .def("to_dict", [](const RunConfig& self) { return ResolvedTable(self); },
             "The resolved configuration as nested dicts.")
        .def("__getitem__", [](const RunConfig& self, const std::string& key) {
                py::object node = ResolvedTable(self);
                for (std::string_view part : Split(key, '.')) {
                    py::str name{std::string(part)};
                    if (!py::isinstance<py::dict>(node) || !node.cast<py::dict>().contains(name)) throw py::key_error(key);
                    node = node[name];
                }
                return node;
            }, py::arg("key"), "The resolved value of a dotted key (config['slm.pitch']).")
        .def_property_readonly("file", [](const RunConfig& self) { return self.file; })
        .def_property_readonly("settings", [](const RunConfig& self) { return self.settings; },
                               "The assignments, as --set takes them.")
        .def_property_readonly("width", [](const RunConfig& self) { return self.options.slm.width; })
        .def_property_readonly("height", [](const RunConfig& self) { return self.options.slm.height; })
        .def("__repr__", [](const RunConfig& self) {
            std::string text = "holo.Config(";
            if (!self.file.empty()) text += "file=" + TomlQuote(self.file) + ", ";
            text += "[";
            for (std::size_t i = 0; i < self.settings.size(); ++i) text += (i ? ", " : "") + TomlQuote(self.settings[i]);
            return text + "])";
        });

    py::class_<PyRenderer>(m, "Renderer", "Renders a scene's phase maps frame by frame (include/holo/holo.h).")
        .def(py::init([](const py::object& config) { return std::make_unique<PyRenderer>(ConfigArg(config)); }),
             py::arg("config") = py::none())
        .def("load_scene", &PyRenderer::LoadScene, py::arg("path") = py::none(),
             "Loads a glTF/OBJ/PLY/COLLADA scene (None: the built-in demo scene).")
        .def("set_camera", &PyRenderer::SetCamera, py::arg("position"), py::arg("target"),
             py::arg("up") = std::array<double, 3>{0, 1, 0}, py::arg("fov_y") = 40.0,
             "The camera, in scene units; fov_y is the vertical field of view in degrees.")
        .def("set", &PyRenderer::Set, py::arg("overrides"), "Applies more keys ({'render.points': 50000}).")
        .def("render_frame", &PyRenderer::RenderFrame, py::arg("frame") = 0,
             "Frame f's three phase maps (r, g, b), uint8 (3, H, W).")
        .def("refine", &PyRenderer::Refine,
             "Adds one more batch of render.points to the accumulated field; its phase maps, uint8 (3, H, W).")
        .def("reset_accumulation", &PyRenderer::ResetAccumulation)
        .def_property_readonly("accumulated_batches", &PyRenderer::AccumulatedBatches)
        .def_property_readonly("width", &PyRenderer::Width)
        .def_property_readonly("height", &PyRenderer::Height)
        .def_property_readonly("required_bytes", &PyRenderer::RequiredBytes)
        .def_property_readonly("timings", [](PyRenderer& self) { return self.Timings().milliseconds; },
                               "The last frame's stage times, milliseconds.")
        .def_property_readonly("counters", [](PyRenderer& self) { return self.Timings().counters; },
                               "The last frame's counters (points, fragments, rays, ...).")
        .def_property_readonly("channel_energy", [](PyRenderer& self) { return self.Energy(); },
                               "The energy each channel's recording planes received in the last frame (r, g, b).");

    m.def("_time_frames_in_cpp", [](PyRenderer& renderer, const std::vector<int>& frames) {
        return renderer.TimeDirect(frames);
    }, py::arg("renderer"), py::arg("frames"));
    m.def("point_field", &PointField, py::arg("x"), py::arg("y"), py::arg("z"), py::arg("amplitude"), py::arg("phase"),
          py::arg("channel"), py::arg("config") = py::none(), py::arg("propagate") = true,
          "The SLM field of hologram-space points (metres, z = z_w - d'), as holo field computes it.");
    m.def("propagate", &Propagate, py::arg("field"), py::arg("z"), py::arg("wavelength"), py::arg("pitch"),
          py::kw_only(), py::arg("padding") = "linear", py::arg("pupil") = py::none(),
          "Band-limited angular spectrum propagation by z metres; the same grid out.");
    m.def("encode_phase", &EncodePhaseArray, py::arg("field"), py::arg("lut") = py::none(),
          "8-bit phase levels of a complex field through a LUT (None: linear).");
    m.def("decode_phase", &DecodePhaseArray, py::arg("levels"), py::arg("lut") = py::none(),
          "The phase in radians the SLM shows for each level.");
    m.def("reconstruct", &ReconstructArray, py::arg("phase_maps"), py::arg("focus"), py::arg("pupil") = py::none(),
          py::kw_only(), py::arg("config") = py::none(), py::arg("power") = py::none(),
          "What an eye focused at `focus` metres from the SLM sees: linear intensity, float32 (H, W, 3).");
    m.def("channel_powers", &ChannelPowersArray, py::arg("energy"),
          "Laser powers (F, 3) from per-frame channel energies (F, 3), as channel_power.json's power.");
    m.def("points", &Points, py::arg("config") = py::none(), py::arg("frame") = 0,
          "The scattered, shaded, projected points of a scene, as holo points writes them.");
    m.def(
        "vulkan_devices",
        [](const std::string& device) {
            std::optional<std::size_t> chosen;
            std::string why;
            const std::vector<GpuDeviceInfo> devices = ListVulkanDevices(device, chosen, why);
            py::list out;
            for (std::size_t i = 0; i < devices.size(); ++i) {
                py::dict d;
                d["index"] = i;
                d["name"] = devices[i].name;
                d["kind"] = GpuDeviceKind(devices[i].rank);
                d["usable"] = devices[i].unusable.empty();
                d["why"] = devices[i].unusable;
                d["chosen"] = chosen == i;
                out.append(d);
            }
            return out;
        },
        py::arg("device") = "auto",
        "The Vulkan devices as holo info --devices lists them (dicts: index, name, kind, usable, why, chosen), "
        "`chosen` the one render.device = `device` takes; [] without a Vulkan driver or build.");

    py::module_ metrics = m.def_submodule("metrics", "Image quality: PSNR, SSIM, FLIP (docs/evaluation.md).");
    metrics.def("psnr", [](const py::object& image, const py::object& reference, double dataRange) {
        return Metric(image, reference, "psnr", [dataRange](const std::vector<RealPlane>& a, const std::vector<RealPlane>& b) {
            return Psnr(a, b, dataRange);
        });
    }, py::arg("image"), py::arg("reference"), py::arg("data_range") = 1.0, "PSNR in dB over all pixels and channels.");
    metrics.def("ssim", [](const py::object& image, const py::object& reference, double dataRange) {
        return Metric(image, reference, "ssim", [dataRange](const std::vector<RealPlane>& a, const std::vector<RealPlane>& b) {
            return Ssim(a, b, dataRange);
        });
    }, py::arg("image"), py::arg("reference"), py::arg("data_range") = 1.0, "Mean SSIM (Gaussian window), per channel then averaged.");
    metrics.def("flip", [](const py::object& image, const py::object& reference, double ppd) {
        CheckFlipChannels(image, "flip: image");
        CheckFlipChannels(reference, "flip: reference");
        return Metric(image, reference, "flip", [ppd](const std::vector<RealPlane>& a, const std::vector<RealPlane>& b) {
            return MeanFlip(a, b, FlipOptions{ppd});
        });
    }, py::arg("image"), py::arg("reference"), py::arg("pixels_per_degree") = 67.02, "Mean LDR-FLIP of linear RGB images.");
    metrics.def("flip_map", [](const py::object& image, const py::object& reference, double ppd) {
        CheckFlipChannels(image, "flip_map: image");
        CheckFlipChannels(reference, "flip_map: reference");
        RealPlane map = Metric(image, reference, "flip_map", [ppd](const std::vector<RealPlane>& a, const std::vector<RealPlane>& b) {
            return FlipErrorMap(a, b, FlipOptions{ppd});
        });
        const py::ssize_t h = map.height, w = map.width;
        return Adopt<float>(std::move(map), +[](RealPlane& p) { return p.data.data(); }, {h, w});
    }, py::arg("image"), py::arg("reference"), py::arg("pixels_per_degree") = 67.02, "Per-pixel LDR-FLIP, float32 (H, W).");
}
