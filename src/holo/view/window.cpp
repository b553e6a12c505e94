#include "holo/view/window.h"

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <fmt/core.h>
#include <imgui.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <map>
#include <thread>

#include "holo/io/png.h"
#include "holo/pipeline/hologram_files.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"
#include "holo/util/timing.h"
#include "holo/view/gl.h"
#include "holo/view/save.h"
#include "holo/view/slm_window.h"

namespace holo::view {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

constexpr float kPanelWidth = 340.0f;  // the controls, left
constexpr double kUiHz = 60.0;         // the window's frame rate cap without vsync

// Dear ImGui's context and its GLFW and OpenGL 3 backends for one window.
class ImGuiSession {
  public:
    explicit ImGuiSession(GLFWwindow* window) {
        IMGUI_CHECKVERSION();
        ImGui::CreateContext();
        ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
        ImGui::StyleColorsDark();
        ImGui_ImplGlfw_InitForOpenGL(window, true);
        ImGui_ImplOpenGL3_Init("#version 330 core");
    }
    ~ImGuiSession() {
        ImGui_ImplOpenGL3_Shutdown();
        ImGui_ImplGlfw_Shutdown();
        ImGui::DestroyContext();
    }
};

struct WindowHandle {
    GLFWwindow* window = nullptr;
    ~WindowHandle() {
        if (window) glfwDestroyWindow(window);
    }
};

// The largest rectangle of the texture's aspect ratio centred in [min, max].
struct Rect {
    ImVec2 min, max;
    bool Contains(ImVec2 p) const { return p.x >= min.x && p.x < max.x && p.y >= min.y && p.y < max.y; }
    float Width() const { return max.x - min.x; }
    float Height() const { return max.y - min.y; }
};

Rect Fit(int width, int height, ImVec2 min, ImVec2 max) {
    float areaW = std::max(1.0f, max.x - min.x), areaH = std::max(1.0f, max.y - min.y);
    float aspect = height > 0 ? float(width) / float(height) : 16.0f / 9.0f;
    float w = areaW, h = areaW / aspect;
    if (h > areaH) h = areaH, w = areaH * aspect;
    ImVec2 origin(min.x + 0.5f * (areaW - w), min.y + 0.5f * (areaH - h));
    return {origin, ImVec2(origin.x + w, origin.y + h)};
}

const char* PhaseViewName(PhaseView view) {
    switch (view) {
        case PhaseView::PackedRgb:
            return "packed RGB";
        case PhaseView::Red:
            return "red channel";
        case PhaseView::Green:
            return "green channel";
        case PhaseView::Blue:
            return "blue channel";
    }
    return "?";
}

// What the window keeps besides the ViewState.
struct UiState {
    bool gazeFollowsMouse = true;
    bool requestScreenshot = false;
    bool requestSave = false;
    std::string message;  // the last save's outcome
    double uiFps = 0.0;
    std::vector<std::future<std::string>> saves;  // background writes; each returns its message
};

// Time for each stage as a row: the pipeline's, then the viewer's own.
void DrawTimings(const Stats& stats) {
    static const char* kStages[][2] = {
        {"scatter", "scatter"},       {"shade", "shade"},
        {"occlusion", "occlusion"},   {"splat", "splat"},
        {"propagate", "propagate"},   {"encode", "encode"},
        {"total", "hologram total"},  {"reconstruct", "reconstruct"},
        {"display", "display scale"}, {"step", "frame (all)"},
    };
    if (ImGui::BeginTable("timings", 2, ImGuiTableFlags_SizingStretchProp)) {
        for (auto& [key, label] : kStages) {
            auto it = stats.milliseconds.find(key);
            if (it == stats.milliseconds.end()) continue;
            ImGui::TableNextRow();
            ImGui::TableSetColumnIndex(0);
            ImGui::TextUnformatted(label);
            ImGui::TableSetColumnIndex(1);
            ImGui::Text("%8.1f ms", it->second);
        }
        ImGui::EndTable();
    }
}

void DrawControls(Controls& c, Camera& camera, bool& resetCamera, UiState& ui, const ViewState& state,
                  const ViewImages& images, bool slmOutput, const std::string& slmWarning) {
    const RunOptions& base = state.Base();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(kPanelWidth, ImGui::GetIO().DisplaySize.y));
    ImGui::Begin("holo view", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);

    // ---- Status ----
    if (!images.error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "%s", images.error.c_str());
    ImGui::Text("%d x %d, %d frame(s) accumulated%s", images.options.slm.width, images.options.slm.height,
                images.accumulated, images.idle ? " (done)" : "");
    ImGui::Text("holograms %.1f frames/s, UI %.0f frames/s", images.framesPerSecond, ui.uiFps);
    if (!slmWarning.empty()) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s", slmWarning.c_str());
    if (ImGui::CollapsingHeader("Timings (last frame)", ImGuiTreeNodeFlags_DefaultOpen))
        DrawTimings(images.frameStats);

    // ---- Holograms: a change restarts rendering ----
    if (ImGui::CollapsingHeader("Holograms", ImGuiTreeNodeFlags_DefaultOpen)) {
        const int64_t minPoints = 100, maxPoints = 4000000;
        ImGui::SliderScalar("n_p", ImGuiDataType_S64, &c.points, &minPoints, &maxPoints, "%lld",
                            ImGuiSliderFlags_Logarithmic);
        ImGui::SliderInt("n_h", &c.frames, 1, 100, "%d", ImGuiSliderFlags_Logarithmic);
        float radius = float(c.radiusScale);
        if (ImGui::SliderFloat("radius scale", &radius, 1.0f / 16.0f, 1.0f, "%.4f",
                               ImGuiSliderFlags_Logarithmic))
            c.radiusScale = radius;
        std::vector<std::string> methods = ScatterMethods();
        if (std::find(methods.begin(), methods.end(), c.scatter) == methods.end())
            methods.push_back(c.scatter);
        if (ImGui::BeginCombo("scatter", c.scatter.c_str())) {
            for (const std::string& m : methods)
                if (ImGui::Selectable(m.c_str(), m == c.scatter)) c.scatter = m;
            ImGui::EndCombo();
        }
        int trig = c.trig == TrigMode::Fast ? 1 : 0;
        if (ImGui::Combo("trig", &trig, "accurate\0fast (parabolic)\0"))
            c.trig = trig ? TrigMode::Fast : TrigMode::Accurate;
        std::string configured = fmt::format("configured ({} x {})", base.slm.width, base.slm.height);
        if (ImGui::BeginCombo("SLM", c.slmPreset.empty() ? configured.c_str() : c.slmPreset.c_str())) {
            if (ImGui::Selectable(configured.c_str(), c.slmPreset.empty())) c.slmPreset.clear();
            if (ImGui::Selectable("holoeye-luna (1920 x 1080)", c.slmPreset == "holoeye-luna"))
                c.slmPreset = "holoeye-luna";
            ImGui::EndCombo();
        }
        static const int kPreviews[][2] = {{0, 0}, {960, 540}, {480, 270}};
        int preview = 0;
        for (int k = 0; k < 3; ++k)
            if (c.previewWidth == kPreviews[k][0] && c.previewHeight == kPreviews[k][1]) preview = k;
        if (slmOutput) ImGui::BeginDisabled();
        if (ImGui::Combo("resolution", &preview, "full SLM size\0preview 960 x 540\0preview 480 x 270\0"))
            c.previewWidth = kPreviews[preview][0], c.previewHeight = kPreviews[preview][1];
        if (slmOutput) ImGui::EndDisabled();
        ImGui::Checkbox("foveated sampling", &c.foveated);
        ImGui::SameLine();
        ImGui::Checkbox("gaze = mouse", &ui.gazeFollowsMouse);
        if (c.foveated) ImGui::Text("gaze (%.3f, %.3f) NDC", c.gaze[0], c.gaze[1]);
        const uint64_t step = 1;
        ImGui::InputScalar("seed", ImGuiDataType_U64, &c.seed, &step);
    }

    // ---- Reconstruction: a change re-runs it from the kept phase maps ----
    if (ImGui::CollapsingHeader("Reconstruction", ImGuiTreeNodeFlags_DefaultOpen)) {
        auto range = FocusRange(base.hologram);
        float focusMm = float(c.focus * 1e3);
        if (ImGui::SliderFloat("focus z", &focusMm, float(range[0] * 1e3), float(range[1] * 1e3), "%.3f mm"))
            c.focus = focusMm * 1e-3;
        ImGui::TextDisabled("in focus: depth d' = %.3f mm", (base.hologram.wrpDistance - c.focus) * 1e3);
        ImGui::Checkbox("pupil", &c.pupilOn);
        if (c.pupilOn) {
            float centre[2] = {float(c.pupil.cx), float(c.pupil.cy)};
            if (ImGui::SliderFloat2("pupil centre", centre, -1.0f, 1.0f, "%.3f"))
                c.pupil.cx = centre[0], c.pupil.cy = centre[1];
            float r = float(c.pupil.radius);
            if (ImGui::SliderFloat("pupil radius", &r, 0.02f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic))
                c.pupil.radius = r;
        }
        ImGui::SliderInt("accumulate", &c.maxAccumulate, 1, 4096, "%d frames", ImGuiSliderFlags_Logarithmic);
        int view = int(c.phaseView);
        if (ImGui::Combo("phase panel", &view, "packed RGB\0red\0green\0blue\0"))
            c.phaseView = PhaseView(view);
    }

    // ---- Camera ----
    if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) {
        int mode = camera.CurrentMode() == Camera::Mode::Fly ? 1 : 0;
        ImGui::RadioButton("orbit", &mode, 0);
        ImGui::SameLine();
        ImGui::RadioButton("fly", &mode, 1);
        camera.SetMode(mode ? Camera::Mode::Fly : Camera::Mode::Orbit);
        float fov = float(camera.FovY());
        if (ImGui::SliderFloat("fov y", &fov, 5.0f, 120.0f, "%.1f deg")) camera.SetFovY(fov);
        Vec3 p = camera.Position(), t = camera.Target();
        ImGui::Text("eye    (%.2f, %.2f, %.2f)", p[0], p[1], p[2]);
        ImGui::Text("target (%.2f, %.2f, %.2f)", t[0], t[1], t[2]);
        if (ImGui::Button("reset camera (R)")) resetCamera = true;
    }

    // ---- Output ----
    if (ImGui::Button("screenshot (P)")) ui.requestScreenshot = true;
    ImGui::SameLine();
    if (ImGui::Button("save holograms (H)")) ui.requestSave = true;
    if (!ui.message.empty()) ImGui::TextWrapped("%s", ui.message.c_str());
    ImGui::Separator();
    ImGui::TextDisabled("drag: orbit/look  right drag: pan  wheel: dolly");
    ImGui::TextDisabled("Tab: orbit/fly  WASD QE: fly  Shift: faster");
    ImGui::TextDisabled("Esc: quit");
    ImGui::End();
}

// Mouse and keys over the reconstruction panel move the camera; the mouse sets the gaze.
void HandleInput(const ImGuiIO& io, const Rect& panel, Camera& camera, Controls& c, const UiState& ui,
                 double dt, bool& resetCamera, bool& toggleMode) {
    const bool mouseFree = !io.WantCaptureMouse;
    const bool keysFree = !io.WantCaptureKeyboard;
    const bool over = panel.Contains(io.MousePos);
    const double scale = 2.0 * std::tan(0.5 * camera.FovY() * kPi / 180.0) / std::max(1.0f, panel.Height());
    if (mouseFree && over) {
        // Rotation: a drag across the panel's height turns by about 180 degrees.
        const double radiansPerPixel = kPi / std::max(1.0f, panel.Height());
        if (ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f))
            camera.Rotate(io.MouseDelta.x * radiansPerPixel, -io.MouseDelta.y * radiansPerPixel);
        if (ImGui::IsMouseDragging(ImGuiMouseButton_Right, 0.0f) ||
            ImGui::IsMouseDragging(ImGuiMouseButton_Middle, 0.0f))
            camera.Pan(-io.MouseDelta.x * scale * camera.Distance(),
                       io.MouseDelta.y * scale * camera.Distance());
        if (io.MouseWheel != 0.0f) {
            if (camera.CurrentMode() == Camera::Mode::Orbit)
                camera.Dolly(std::pow(0.9, double(io.MouseWheel)));
            else
                camera.Fly(0.1 * camera.Distance() * io.MouseWheel, 0.0, 0.0);
        }
        if (c.foveated && ui.gazeFollowsMouse) {
            c.gaze[0] = 2.0 * (io.MousePos.x - panel.min.x) / panel.Width() - 1.0;
            c.gaze[1] = 1.0 - 2.0 * (io.MousePos.y - panel.min.y) / panel.Height();
        }
    }
    if (!keysFree) return;
    if (ImGui::IsKeyPressed(GLFW_KEY_TAB)) toggleMode = true;
    if (ImGui::IsKeyPressed(GLFW_KEY_R)) resetCamera = true;
    if (camera.CurrentMode() == Camera::Mode::Fly) {
        // Fly speed: the pivot distance per second, four times with Shift.
        double speed = camera.Distance() * dt * (io.KeyShift ? 4.0 : 1.0);
        double f = 0, r = 0, u = 0;
        if (ImGui::IsKeyDown(GLFW_KEY_W)) f += speed;
        if (ImGui::IsKeyDown(GLFW_KEY_S)) f -= speed;
        if (ImGui::IsKeyDown(GLFW_KEY_D)) r += speed;
        if (ImGui::IsKeyDown(GLFW_KEY_A)) r -= speed;
        if (ImGui::IsKeyDown(GLFW_KEY_E)) u += speed;
        if (ImGui::IsKeyDown(GLFW_KEY_Q)) u -= speed;
        if (f != 0 || r != 0 || u != 0) camera.Fly(f, r, u);
    }
}

std::string WriteScreenshot(const std::string& path, Image image) {
    std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    WritePng(path, image);
    return path;
}

// --benchmark-seconds: three phases of equal length after the first frame (which pays for
// FFT plans): "idle" redraws the window only when a new image arrives (a user watching),
// "busy" redraws at the frame cap (a user moving the mouse over the controls), "orbit" turns
// the camera a little every frame (a user dragging: every frame restarts the render).
struct BenchmarkPhase {
    const char* name = "";
    Clock::time_point start;
    double seconds = 0.0;
    std::vector<double> intervalsMs;  // between window redraws
    uint64_t firstSerial = 0, lastSerial = 0;
    int64_t restartsBefore = 0, abandonedBefore = 0, restarts = 0, abandoned = 0;
    double cpuBefore = 0.0, cpuSeconds = 0.0;  // the process's user + system time
    std::map<std::string, std::vector<double>> stageMs;
};

// User + system CPU seconds of the whole process so far (all threads).
double ProcessCpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

struct Benchmark {
    double seconds = 0.0;  // all phases
    int phase = -1;        // -1: waiting for the first frame; 3: done
    BenchmarkPhase phases[3];
    int64_t points = 0;

    bool Active() const { return seconds > 0.0 && phase >= 0 && phase < 3; }
    bool Busy() const { return Active() && phase >= 1; }
    bool Orbit() const { return Active() && phase == 2; }

    // Advances the phases; returns true when the benchmark is over.
    bool Update(const ViewImages& images, const RenderWorker& worker) {
        if (seconds <= 0.0) return false;
        const auto now = Clock::now();
        auto begin = [&](int k) {
            static const char* kNames[3] = {"idle", "busy", "orbit"};
            phase = k;
            BenchmarkPhase& p = phases[k];
            p.name = kNames[k];
            p.start = now;
            p.firstSerial = p.lastSerial = images.serial;
            p.restartsBefore = worker.GetCounters().restarts;
            p.abandonedBefore = worker.GetCounters().framesAbandoned;
            p.cpuBefore = ProcessCpuSeconds();
        };
        if (phase < 0) {
            if (images.serial > 0) begin(0);
            return false;
        }
        BenchmarkPhase& p = phases[phase];
        p.seconds = Seconds(now - p.start);
        if (p.seconds < seconds / 3.0) return false;
        p.restarts = worker.GetCounters().restarts - p.restartsBefore;
        p.abandoned = worker.GetCounters().framesAbandoned - p.abandonedBefore;
        p.cpuSeconds = ProcessCpuSeconds() - p.cpuBefore;
        if (phase == 2) {
            phase = 3;
            return true;
        }
        begin(phase + 1);
        return false;
    }
    void Redrawn(double intervalMs, const ViewImages& images, bool newImage) {
        if (!Active()) return;
        BenchmarkPhase& p = phases[phase];
        p.intervalsMs.push_back(intervalMs);
        if (newImage && images.serial > p.lastSerial) {
            p.lastSerial = images.serial;
            for (auto& [stage, ms] : images.frameStats.milliseconds) p.stageMs[stage].push_back(ms);
            auto it = images.frameStats.counters.find("points");
            if (it != images.frameStats.counters.end()) points = it->second;
        }
    }

    void Print(const RunOptions& options) const {
        double load = 0.0;
        if (FILE* f = std::fopen("/proc/loadavg", "r")) {
            if (std::fscanf(f, "%lf", &load) != 1) load = 0.0;
            std::fclose(f);
        }
        fmt::print(
            "holo view benchmark: {} x {}, {} points per frame, r = {}, {} thread(s), load average {:.2f}\n",
            options.slm.width, options.slm.height, points, options.hologram.radiusScale,
            ThreadLimit::Current(), load);
        // CPU time per hologram frame does not depend on what else the machine runs: on an
        // idle machine with C cores a frame takes about cpu / C if the stages scale.
        fmt::print("  {:<6} {:>7} {:>11} {:>10} {:>7} {:>9} {:>13} {:>9} {:>10} {:>13}\n", "phase", "seconds",
                   "window fps", "median ms", "p95 ms", "worst ms", "hologram fps", "restarts", "cpu cores",
                   "cpu ms/frame");
        std::string json =
            fmt::format("{{\"width\": {}, \"height\": {}, \"points\": {}, \"load_average\": {:.2f}",
                        options.slm.width, options.slm.height, points, load);
        for (const BenchmarkPhase& p : phases) {
            const double windowFps = p.seconds > 0 ? double(p.intervalsMs.size()) / p.seconds : 0.0;
            const double hologramFps = p.seconds > 0 ? double(p.lastSerial - p.firstSerial) / p.seconds : 0.0;
            const double worst =
                p.intervalsMs.empty() ? 0.0 : *std::max_element(p.intervalsMs.begin(), p.intervalsMs.end());
            const double cores = p.seconds > 0 ? p.cpuSeconds / p.seconds : 0.0;
            const uint64_t frames = p.lastSerial - p.firstSerial;
            const double cpuPerFrame = frames > 0 ? 1e3 * p.cpuSeconds / double(frames) : 0.0;
            std::vector<double> sorted = p.intervalsMs;
            std::sort(sorted.begin(), sorted.end());
            const double p95 =
                sorted.empty() ? 0.0 : sorted[std::min(sorted.size() - 1, sorted.size() * 95 / 100)];
            fmt::print(
                "  {:<6} {:>7.1f} {:>11.1f} {:>10.1f} {:>7.1f} {:>9.1f} {:>13.2f} {:>9} {:>10.2f} "
                "{:>13.1f}\n",
                p.name, p.seconds, windowFps, Median(p.intervalsMs), p95, worst, hologramFps, p.restarts,
                cores, cpuPerFrame);
            json += fmt::format(
                ", \"{}\": {{\"window_fps\": {:.2f}, \"window_median_ms\": {:.2f}, "
                "\"window_p95_ms\": {:.2f}, \"window_worst_ms\": {:.2f}, \"hologram_fps\": {:.3f}, "
                "\"restarts\": {}, "
                "\"abandoned\": {}, \"cpu_cores\": {:.3f}, \"cpu_ms_per_frame\": {:.2f}}}",
                p.name, windowFps, Median(p.intervalsMs), p95, worst, hologramFps, p.restarts, p.abandoned,
                cores, cpuPerFrame);
        }
        fmt::print("  stage medians while idle:");
        for (auto& [stage, values] : phases[0].stageMs) fmt::print(" {} {:.1f} ms,", stage, Median(values));
        fmt::print("\n{}}}\n", json);
    }
};

// The time of the last input event: the window redraws for half a second after it.
double lastInputTime = -1e9;
void NoteInput() { lastInputTime = glfwGetTime(); }

// Installed before ImGui's backend, which chains to them.
void InstallInputCallbacks(GLFWwindow* window) {
    glfwSetCursorPosCallback(window, [](GLFWwindow*, double, double) { NoteInput(); });
    glfwSetMouseButtonCallback(window, [](GLFWwindow*, int, int, int) { NoteInput(); });
    glfwSetScrollCallback(window, [](GLFWwindow*, double, double) { NoteInput(); });
    glfwSetKeyCallback(window, [](GLFWwindow*, int, int, int, int) { NoteInput(); });
    glfwSetCharCallback(window, [](GLFWwindow*, unsigned int) { NoteInput(); });
    glfwSetWindowFocusCallback(window, [](GLFWwindow*, int) { NoteInput(); });
    glfwSetCursorEnterCallback(window, [](GLFWwindow*, int) { NoteInput(); });
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow*, int, int) { NoteInput(); });
    glfwSetWindowRefreshCallback(window, [](GLFWwindow*) { NoteInput(); });
}

}  // namespace

Stats RunViewer(const RunOptions& options, const SourceFactory& factory, const ViewerSettings& settings) {
    GlfwSession glfw;
    std::unique_ptr<SlmWindow> slm;
    if (settings.slmMonitor >= 0) {
        slm = std::make_unique<SlmWindow>(settings.slmMonitor, "--slm-monitor");
        if (slm->Width() != options.slm.width || slm->Height() != options.slm.height)
            ThrowInput(
                "--slm-monitor {}: monitor '{}' shows {} x {} pixels, the SLM is {} x {} (set slm.width and "
                "slm.height, or slm.preset, to the monitor's mode)",
                settings.slmMonitor, slm->MonitorName(), slm->Width(), slm->Height(), options.slm.width,
                options.slm.height);
    }

    HintOpenGl33Core();
    WindowHandle handle;
    handle.window =
        glfwCreateWindow(settings.windowWidth, settings.windowHeight, "holo view", nullptr, nullptr);
    if (!handle.window)
        ThrowInput("cannot open a {} x {} window with OpenGL 3.3: {}", settings.windowWidth,
                   settings.windowHeight, GlfwSession::LastError());
    GLFWwindow* window = handle.window;
    glfwMakeContextCurrent(window);
    // With the SLM window its vsync paces the loop (one SLM frame per refresh).
    glfwSwapInterval(slm ? 0 : 1);
    InstallInputCallbacks(window);
    ImGuiSession imgui(window);

    ViewState state(options);
    {
        Controls c = state.CurrentControls();
        c.previewWidth = slm ? 0 : settings.previewWidth;
        c.previewHeight = slm ? 0 : settings.previewHeight;
        // --frames-then-exit K: the refinement stops at K, so the screenshot shows exactly K
        // frames (or n_h when that is more).
        c.maxAccumulate = settings.framesThenExit > 0 ? settings.framesThenExit : settings.maxAccumulate;
        c.phaseView = settings.slmView;
        if (settings.focus) c.focus = *settings.focus;
        if (settings.pupil) c.pupilOn = true, c.pupil = *settings.pupil;
        state.Set(c);
    }
    RenderWorker worker(factory);
    worker.Submit(state.Take());

    ViewImages images;
    Texture reconstruction, phase;
    HologramFramePtr phaseShown;
    PhaseView phaseShownView = PhaseView::PackedRgb;
    UiState ui;
    Benchmark benchmark;
    benchmark.seconds = settings.benchmarkSeconds;
    uint64_t drawnSerial = 0;
    auto lastRedraw = Clock::now();
    double fpsWindowStart = glfwGetTime();
    int fpsFrames = 0;
    const double tick = 1.0 / (slm && slm->RefreshHz() > 0 ? double(slm->RefreshHz()) : kUiHz);
    const bool unattended = settings.framesThenExit > 0 || settings.benchmarkSeconds > 0;
    bool firstFrame = true;

    while (!glfwWindowShouldClose(window)) {
        const auto loopStart = Clock::now();
        glfwPollEvents();

        // ---- New images from the worker ----
        const bool newImage = worker.Poll(images);
        if (newImage) {
            if (!images.error.empty() && unattended) ThrowInput("{}", images.error);
            if (images.reconstruction.width > 0) reconstruction.Upload(images.reconstruction, true);
        }
        std::string slmWarning;
        if (slm) {
            const Controls& current = state.CurrentControls();
            const bool fits = !images.holograms.empty() && images.holograms[0]->width == slm->Width() &&
                              images.holograms[0]->height == slm->Height();
            if (fits) {
                slm->SetFrames(images.holograms, current.phaseView);
            } else if (!images.holograms.empty()) {
                slmWarning = fmt::format("SLM output off: holograms are {} x {}, the SLM monitor {} x {}",
                                         images.holograms[0]->width, images.holograms[0]->height,
                                         slm->Width(), slm->Height());
                slm->SetFrames(std::vector<Image>{}, "phase maps");
            }
        }

        // ---- Redraw the window only when something changed, or for a while after input ----
        const bool recentInput = glfwGetTime() - lastInputTime < 0.5;
        const bool redraw = firstFrame || newImage || recentInput || !ui.saves.empty() || benchmark.Busy() ||
                            settings.framesThenExit > 0 || (benchmark.seconds > 0 && !benchmark.Active());
        if (redraw) {
            firstFrame = false;
            const auto now = Clock::now();
            const double intervalMs = Seconds(now - lastRedraw) * 1e3;
            const double dt = std::min(0.1, intervalMs * 1e-3);
            lastRedraw = now;
            const PhaseView phaseView = state.CurrentControls().phaseView;
            if (images.latest && (images.latest != phaseShown || phaseView != phaseShownView)) {
                if (images.phasePanelView == phaseView && images.phasePanel.width > 0)
                    phase.Upload(images.phasePanel, false);  // made by the worker
                else
                    phase.Upload(PhasePanelImage(*images.latest, phaseView, 4), false);
                phaseShown = images.latest;
                phaseShownView = phaseView;
            }

            // ---- The UI: controls, camera, and what they change ----
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            ImGuiIO& io = ImGui::GetIO();
            Controls edit = state.CurrentControls();
            Camera camera = state.CurrentCamera();
            bool resetCamera = false, toggleMode = false;
            DrawControls(edit, camera, resetCamera, ui, state, images, bool(slm), slmWarning);

            const ImVec2 display = io.DisplaySize;
            const float gap = 8.0f, labelHeight = ImGui::GetTextLineHeightWithSpacing() + 4.0f;
            const float half = 0.5f * (display.x - kPanelWidth - 3 * gap);
            const ImVec2 leftMin(kPanelWidth + gap, gap + labelHeight),
                leftMax(kPanelWidth + gap + half, display.y - gap);
            const ImVec2 rightMin(leftMax.x + gap, leftMin.y), rightMax(display.x - gap, display.y - gap);
            const int imageW = images.options.slm.width > 0 ? images.options.slm.width : options.slm.width;
            const int imageH = images.options.slm.height > 0 ? images.options.slm.height : options.slm.height;
            const Rect left = Fit(imageW, imageH, leftMin, leftMax),
                       right = Fit(imageW, imageH, rightMin, rightMax);
            HandleInput(io, left, camera, edit, ui, dt, resetCamera, toggleMode);
            if (!io.WantCaptureKeyboard) {
                if (ImGui::IsKeyPressed(GLFW_KEY_ESCAPE)) glfwSetWindowShouldClose(window, GLFW_TRUE);
                if (ImGui::IsKeyPressed(GLFW_KEY_P)) ui.requestScreenshot = true;
                if (ImGui::IsKeyPressed(GLFW_KEY_H)) ui.requestSave = true;
            }
            if (toggleMode)
                camera.SetMode(camera.CurrentMode() == Camera::Mode::Orbit ? Camera::Mode::Fly
                                                                           : Camera::Mode::Orbit);
            if (benchmark.Orbit()) camera.Rotate(0.01, 0.0);  // a user dragging the view

            const Controls before = state.CurrentControls();
            const uint64_t hologramBefore = state.HologramGeneration(),
                           reconstructionBefore = state.ReconstructionGeneration();
            state.Set(edit);
            if (resetCamera) {
                Camera::Mode mode = camera.CurrentMode();
                state.ResetCamera();
                Camera reset = state.CurrentCamera();
                reset.SetMode(mode);
                state.SetCamera(reset);
            } else {
                state.SetCamera(camera);
            }
            if (!(state.CurrentControls() == before) || state.HologramGeneration() != hologramBefore ||
                state.ReconstructionGeneration() != reconstructionBefore)
                worker.Submit(state.Take());

            // ---- The two panels ----
            ImDrawList* draw = ImGui::GetBackgroundDrawList();
            const ImU32 labelColour = IM_COL32(220, 220, 220, 255), frameColour = IM_COL32(70, 70, 70, 255);
            const bool upToDate = images.reconstructionGeneration == state.ReconstructionGeneration();
            draw->AddText(ImVec2(leftMin.x, gap), labelColour,
                          fmt::format("reconstruction  z = {:.3f} mm  {} frame(s){}", images.focus * 1e3,
                                      images.accumulated, upToDate ? "" : "  (updating)")
                              .c_str());
            draw->AddText(ImVec2(rightMin.x, gap), labelColour,
                          fmt::format("phase map  frame {}  {}", images.latest ? images.latest->frame : 0,
                                      PhaseViewName(state.CurrentControls().phaseView))
                              .c_str());
            draw->AddRect(left.min, left.max, frameColour);
            draw->AddRect(right.min, right.max, frameColour);
            if (!reconstruction.Empty())
                draw->AddImage(ImTextureID(intptr_t(reconstruction.Id())), left.min, left.max);
            if (!phase.Empty()) draw->AddImage(ImTextureID(intptr_t(phase.Id())), right.min, right.max);
            if (edit.foveated) {
                ImVec2 g(left.min.x + float(0.5 * (edit.gaze[0] + 1.0)) * left.Width(),
                         left.min.y + float(0.5 * (1.0 - edit.gaze[1])) * left.Height());
                draw->AddCircle(g, 6.0f, IM_COL32(255, 255, 0, 200));
            }

            ImGui::Render();
            int fbWidth = 0, fbHeight = 0;
            glfwGetFramebufferSize(window, &fbWidth, &fbHeight);
            glViewport(0, 0, fbWidth, fbHeight);
            glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            const bool showsNewImage = images.serial != drawnSerial;
            drawnSerial = images.serial;

            // ---- Read back what was drawn: screenshot button, --frames-then-exit ----
            const bool imagesCurrent = images.hologramGeneration == state.HologramGeneration() &&
                                       images.reconstructionGeneration == state.ReconstructionGeneration();
            const bool exitNow = settings.framesThenExit > 0 && imagesCurrent && images.error.empty() &&
                                 images.accumulated >= settings.framesThenExit && images.serial > 0;
            if (ui.requestScreenshot || (exitNow && !settings.screenshot.empty())) {
                glReadBuffer(GL_BACK);
                Image shot = ReadFramebuffer(fbWidth, fbHeight);
                if (exitNow && !settings.screenshot.empty()) {
                    WriteScreenshot(settings.screenshot, std::move(shot));
                } else {
                    std::string path = NextFreePath(settings.outDir, "screenshot", ".png");
                    ui.saves.push_back(
                        std::async(std::launch::async, [path, shot = std::move(shot)]() mutable {
                            return "saved " + WriteScreenshot(path, std::move(shot));
                        }));
                }
                ui.requestScreenshot = false;
            }
            if (ui.requestSave) {
                ui.requestSave = false;
                if (images.holograms.empty()) {
                    ui.message = "nothing rendered yet";
                } else {
                    std::string directory = NextFreePath(settings.outDir, "holograms", "");
                    ui.saves.push_back(
                        std::async(std::launch::async, [directory, frames = images.holograms,
                                                        options = images.options, stats = images.frameStats] {
                            SaveHolograms(directory, frames, options, stats);
                            return fmt::format("saved {} frame(s) to {}", frames.size(), directory);
                        }));
                    ui.message = "saving holograms...";
                }
            }
            for (auto it = ui.saves.begin(); it != ui.saves.end();) {
                if (it->wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
                    ++it;
                    continue;
                }
                try {
                    ui.message = it->get();
                } catch (const std::exception& e) {
                    ui.message = std::string("save failed: ") + e.what();
                }
                it = ui.saves.erase(it);
            }
            glfwSwapBuffers(window);
            ++fpsFrames;
            benchmark.Redrawn(intervalMs, images, showsNewImage);
            if (exitNow) {
                fmt::print("holo view: {} frame(s) accumulated{}\n", images.accumulated,
                           settings.screenshot.empty() ? "" : ", screenshot " + settings.screenshot);
                break;
            }
        }

        // ---- The SLM output: the next time-multiplexed frame, every refresh ----
        if (slm) slm->Present();

        // ---- Rates, benchmark ----
        const double now = glfwGetTime();
        if (now - fpsWindowStart >= 0.5) {
            ui.uiFps = fpsFrames / (now - fpsWindowStart);
            fpsWindowStart = now;
            fpsFrames = 0;
        }
        if (benchmark.Update(images, worker)) {
            benchmark.Print(state.HologramOptions());
            break;
        }

        // ---- Pace: at most one redraw per tick; without redraws, sleep until an event ----
        const double spent = Seconds(Clock::now() - loopStart);
        if (!redraw && !slm) {
            glfwWaitEventsTimeout(tick);  // new images are polled at the tick's rate
        } else if (spent < tick) {
            std::this_thread::sleep_for(std::chrono::duration<double>(tick - spent));
        }
    }
    for (auto& save : ui.saves) save.wait();
    return images.frameStats;
}

void RunSlm(const RunOptions& options, const SourceFactory& factory, const SlmSettings& settings) {
    // Images first: a bad file is reported before any window opens.
    std::vector<Image> frames;
    for (const std::string& path : settings.images) frames.push_back(ReadPng(path));
    GlfwSession glfw;
    SlmWindow slm(settings.monitor, "--monitor");
    fmt::print("holo slm: monitor {} '{}' {} x {} at {} Hz\n", settings.monitor, slm.MonitorName(),
               slm.Width(), slm.Height(), slm.RefreshHz());
    std::fflush(stdout);
    if (!frames.empty()) {
        for (std::size_t k = 0; k < frames.size(); ++k)
            if (frames[k].width != slm.Width() || frames[k].height != slm.Height())
                ThrowInput(
                    "{}: {} x {} pixels, monitor {} '{}' shows {} x {}: the SLM needs one image pixel per "
                    "screen pixel",
                    settings.images[k], frames[k].width, frames[k].height, settings.monitor,
                    slm.MonitorName(), slm.Width(), slm.Height());
        slm.SetFrames(frames, settings.images.size() == 1 ? settings.images[0] : "--slm-image");
        // The operator sets the lasers: the set's channel powers, when it has them.
        const std::filesystem::path powerFile =
            std::filesystem::path(settings.images[0]).parent_path() / "channel_power.json";
        std::error_code ec;
        if (std::filesystem::exists(powerFile, ec))
            fmt::print("holo slm: {}: {}\n", powerFile.string(),
                       FormatChannelPowers(ReadChannelPowers(powerFile.string(), 0, true)));
    } else {
        if (slm.Width() != options.slm.width || slm.Height() != options.slm.height)
            ThrowInput(
                "--monitor {}: monitor '{}' shows {} x {} pixels, the SLM is {} x {} (set slm.width and "
                "slm.height, or slm.preset, to the monitor's mode)",
                settings.monitor, slm.MonitorName(), slm.Width(), slm.Height(), options.slm.width,
                options.slm.height);
        // Render the n_h frames, then show them.
        ViewState state(options);
        RenderWorker worker(factory);
        worker.Submit(state.Take());
        ViewImages images;
        while (!slm.ShouldClose()) {
            glfwPollEvents();
            if (worker.Poll(images) && !images.error.empty()) ThrowInput("{}", images.error);
            if (int(images.holograms.size()) >= options.render.frames) break;
            slm.Present();  // black until the frames are there
        }
        slm.SetFrames(images.holograms, settings.view);
        fmt::print("holo slm: {} frame(s) of {} x {}\n", images.holograms.size(), options.slm.width,
                   options.slm.height);
        std::vector<std::array<double, kChannels>> energy;
        for (const HologramFramePtr& frame : images.holograms) energy.push_back(frame->energy);
        fmt::print("holo slm: {}\n", FormatChannelPowers(PowersFromEnergies(energy)));
    }
    const double tick = 1.0 / (slm.RefreshHz() > 0 ? slm.RefreshHz() : kUiHz);
    while (!slm.ShouldClose()) {
        const auto start = Clock::now();
        glfwPollEvents();
        if (glfwGetKey(slm.Handle(), GLFW_KEY_ESCAPE) == GLFW_PRESS) break;
        const bool last = settings.framesThenExit > 0 && slm.Presented() + 1 >= settings.framesThenExit;
        Image drawn = slm.Present(last && !settings.screenshot.empty());
        if (last) {
            if (!settings.screenshot.empty()) WriteScreenshot(settings.screenshot, std::move(drawn));
            fmt::print("holo slm: {} refresh(es) shown{}\n", slm.Presented(),
                       settings.screenshot.empty() ? "" : ", screenshot " + settings.screenshot);
            break;
        }
        // Vsync blocks in the swap; where the display has none, one frame per refresh period.
        const double spent = Seconds(Clock::now() - start);
        if (spent < 0.5 * tick) std::this_thread::sleep_for(std::chrono::duration<double>(tick - spent));
    }
}

}  // namespace holo::view
