// `holo bench [CONFIG] [--quick|--full] [--json]`: the paper's timing tables on this machine,
// as a readable table or one JSON document (medians after a warm-up).
// `holo bench [CONFIG] --plan [--json]`: measures the FFT plans of the run's grids into the
// wisdom of the cache folder, for propagate.fft_planner = "measure" (docs/propagation.md "FFT
// plans"), and compares them with the default estimated plans.
#include <fmt/core.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <utility>
#include <vector>

#include "holo/cli/cli.h"
#include "holo/eval/paper_bench.h"
#include "holo/eval/table.h"
#include "holo/pipeline/benchmarks.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/project/bench.h"
#include "holo/propagate/asm.h"
#include "holo/splat/tile.h"
#include "holo/util/error.h"
#include "holo/util/json.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace {

struct BenchArgs {
    CommonArgs common;
    bool quick = false;
    bool full = false;
    bool json = false;
    bool saveCosts = false;
    bool plan = false;
    std::vector<int64_t> sweep;  // --sweep: Table 2's and Table 5's n_p instead of the mode's
};

// The FFT grids of a run: WRP -> SLM (the WRP grid, or with "linear" its padded grid) and,
// with "linear", the reconstruction's 2 N_slm - 1.
std::vector<std::pair<int, int>> RunFftGrids(const RunOptions& options) {
    WrpLayout layout = ChooseWrpLayout(options);
    const SlmSpec& slm = options.slm;
    if (options.propagate.padding != Padding::Linear) return {{layout.grid.width, layout.grid.height}};
    PaddedLayout wrp = ChoosePaddedLayout(layout.grid.width, layout.grid.height, slm.width, slm.height,
                                          slm.wavelengths[0], options.hologram.wrpDistance, slm.pitch, Padding::Linear);
    PaddedLayout view = ChoosePaddedLayout(slm.width, slm.height, slm.width, slm.height, slm.wavelengths[0],
                                           options.hologram.wrpDistance, slm.pitch, Padding::Linear);
    return {{wrp.gridWidth, wrp.gridHeight}, {view.gridWidth, view.gridHeight}};
}

void RunPlan(const BenchArgs& args) {
    RunOptions options = LoadRunOptions(args.common);
    ThreadLimit threads(options.render.threads);
    const std::string cacheDir = ResolveCacheDirectory(options.propagate.cacheDir);
    if (cacheDir.empty())
        ThrowInput("propagate.cache_dir: no cache folder for the wisdom (set it, $HOLO_CACHE_DIR or $HOME)");
    Json root = Json::MakeObject();
    root["wisdom"] = (std::filesystem::path(cacheDir) / "fftw3f.wisdom").string();
    root["threads"] = ThreadLimit::Current();
    std::vector<std::string> lines;
    for (auto [nx, ny] : RunFftGrids(options)) {
        PlanComparison c = PrepareAndComparePlans(cacheDir, ThreadLimit::Current(), nx, ny, 5);
        std::string grid = fmt::format("{} x {}", nx, ny);
        root["grids"][grid]["planning_seconds"] = c.planningSeconds;
        root["grids"][grid]["from_wisdom"] = c.fromWisdom;
        root["grids"][grid]["estimated_pair_ms"] = c.estimatedMs;
        root["grids"][grid]["measured_pair_ms"] = c.measuredMs;
        lines.push_back(fmt::format("  {:<14}{}  forward + inverse FFT: estimated {:.1f} ms, measured {:.1f} ms ({:.2f}x)",
                                    grid, c.fromWisdom ? "already in the wisdom   " : fmt::format("measured in {:6.1f} s  ", c.planningSeconds),
                                    c.estimatedMs, c.measuredMs, c.estimatedMs / c.measuredMs));
    }
    if (args.json) {
        fmt::print("{}\n", root.Dump());
        return;
    }
    fmt::print("holo bench --plan: FFT wisdom in {} ({} threads)\n", root["wisdom"].AsString(), ThreadLimit::Current());
    for (const std::string& line : lines) fmt::print("{}\n", line);
    fmt::print("Used with propagate.fft_planner = \"measure\" (the last bits of the output then depend on the wisdom).\n");
}

void RunBench(const BenchArgs& args) {
    RunOptions options = LoadRunOptions(args.common);
    ThreadLimit threads(options.render.threads);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));
    const int repetitions = args.full ? 9 : 5;
    const std::string mode = args.full ? "full" : "quick";

    Json root = Json::MakeObject();
    MachineInfo machine = DescribeMachine();
    root["machine"]["cpu"] = machine.cpu;
    root["machine"]["threads"] = ThreadLimit::Current();
    root["machine"]["simd"] = ActiveSimdTarget();
    {
        // Vector width of the dispatched target (Highway's names: AVX3* are 512-bit).
        std::string simd = ActiveSimdTarget();
        int bits = simd.rfind("AVX3", 0) == 0   ? 512
                   : simd.rfind("AVX2", 0) == 0 ? 256
                   : simd.rfind("SSE", 0) == 0  ? 128
                                                : 0;
        if (bits) root["machine"]["simd_bits"] = bits;
        root["machine"]["cores"] = machine.cores;
    }
    root["mode"] = mode;
    WrpLayout layout = ChooseWrpLayout(options);
    root["setup"]["slm"] =
        fmt::format("{} x {} at {} um", options.slm.width, options.slm.height, options.slm.pitch * 1e6);
    root["setup"]["wrp_grid"] = fmt::format("{} x {}", layout.grid.width, layout.grid.height);

    std::vector<std::string> table;
    auto row = [&](const std::string& name, const std::string& value) {
        table.push_back(fmt::format("  {:<44}{}", name, value));
    };

    // Point-field kernel: one channel, points uniform over the SLM, depths uniform in [d_min, d_max].
    const int64_t fieldPoints = args.full ? 100000 : 10000;
    double accurateRate = 0.0;
    for (TrigMode trig : {TrigMode::Accurate, TrigMode::Fast}) {
        PointFieldFigures f = BenchPointField(options, fieldPoints, trig, repetitions);
        if (trig == TrigMode::Accurate) accurateRate = f.fragmentsPerSecond;
        std::string key = trig == TrigMode::Accurate ? "point_field" : "point_field_fast";
        root[key]["fragments_per_second"] = f.fragmentsPerSecond;
        root[key]["milliseconds"] = f.medianMs;
        root[key]["fragments"] = int64_t(f.fragments);
        root[key]["points"] = fieldPoints;
        row(fmt::format("{} ({} points, {} trig)", "point field", fieldPoints,
                        trig == TrigMode::Accurate ? "accurate" : "fast"),
            fmt::format("{:.3g} fragments/s  ({:.1f} ms)", f.fragmentsPerSecond, f.medianMs));
    }
    // One band-limited ASM propagation of the WRP grid.
    Timing asmTime = BenchAsm(options, repetitions);
    root["asm"]["milliseconds"] = asmTime.medianMs;
    root["asm"]["grid"] = fmt::format("{} x {}", layout.grid.width, layout.grid.height);
    row(fmt::format("ASM propagation ({} x {})", layout.grid.width, layout.grid.height),
        fmt::format("{:.2f} ms", asmTime.medianMs));

    // The recording-plane cost model's unit costs (recording_planes.h), from the accurate kernel's
    // rate and the propagation (forward FFT, product, inverse FFT) of the WRP grid.
    {
        UnitCosts unit;
        if (accurateRate > 0.0) unit.fragment = 1.0 / accurateRate;
        const double n = double(layout.grid.width) * layout.grid.height;
        const double fftSeconds = 0.5 * (asmTime.medianMs * 1e-3 - unit.pass * n);
        if (fftSeconds > 0.0) unit.fft = fftSeconds / (n * std::log2(n));
        unit.measured = true;
        root["frame_costs"]["fragment_seconds"] = unit.fragment;
        root["frame_costs"]["fft_seconds_per_n_log2_n"] = unit.fft;
        if (args.saveCosts) {
            if (!SaveUnitCosts(options, unit)) ThrowInput("--save-costs: no cache directory (propagate.cache_dir, $HOLO_CACHE_DIR or $HOME)");
            root["frame_costs"]["saved"] = true;
        }
        row("frame costs: fragment, FFT per n log2 n",
            fmt::format("{:.3g} ns, {:.3g} ns{}", unit.fragment * 1e9, unit.fft * 1e9, args.saveCosts ? " (saved)" : ""));
    }

    // Scene stages: points per second of each scatterer, shadow rays per second.
    PointsBenchSpec pointsSpec;
    pointsSpec.points = args.full ? 1000000 : 100000;
    pointsSpec.repetitions = repetitions;
    for (auto& [key, value] : BenchmarkScenePoints(options, pointsSpec)) {
        SetPath(root, key, value);
        row(key, fmt::format("{:.4g}", value));
    }

    // Table 2: per-stage times of one frame (n_h = 1, three channels) over the n_p sweep.
    const std::vector<int64_t> sweep = !args.sweep.empty() ? args.sweep
                                       : args.full ? std::vector<int64_t>{10000, 100000, 500000, 1000000, 4000000}
                                                   : std::vector<int64_t>{10000, 100000};
    const int frameRepetitions = args.full ? 9 : 3;
    auto cell = [](const StageTiming& t) { return fmt::format("{:.2f} ({:.2f})", t.medianMs, t.sdMs); };
    std::vector<std::string> stages{"total",     "scatter", "shade",     "project",
                                    "occlusion", "splat",   "propagate", "encode"};
    // Table 2 twice: the run's recording planes (hologram.wrp, default "auto") under render.*,
    // and the paper's single far plane under render_paper.*, with fragments and the layout.
    auto makeTable2 = [&](const std::string& name, const std::string& title, const std::string& prefix,
                          const RunOptions& runOptions, bool withPaper) {
        std::vector<TableColumn> columns{{"n_p", "n_p", -1}};
        for (const std::string& s : stages) columns.push_back({s, s + " ms", -1});
        columns.push_back({"fragments", "fragments", -1});
        columns.push_back({"planes", "recording planes", -1});
        if (withPaper)
            for (const char* s : {"total", "splat", "scatter", "shade", "propagate"})
                columns.push_back({std::string("paper_") + s, std::string("paper ") + s, -1});
        ResultTable t(name, title, columns);
        const std::vector<FrameStageTimes> frameTimes = BenchFrameStages(runOptions, sweep, 1, frameRepetitions);
        for (const FrameStageTimes& f : frameTimes) {
            SetPath(root, fmt::format("{}.{}.fragments", prefix, f.points), f.fragments);
            SetPath(root, fmt::format("{}.{}.splat_fragments_per_second", prefix, f.points), f.splatFragmentsPerSecond);
            SetPath(root, fmt::format("{}.{}.planes", prefix, f.points), f.planes);
            std::vector<TableCell> cells{f.points};
            for (const std::string& s : stages) {
                auto it = f.stages.find(s);
                if (it == f.stages.end()) {
                    cells.push_back(std::monostate{});
                    continue;
                }
                cells.push_back(cell(it->second));
                SetPath(root, fmt::format("{}.{}.{}.milliseconds", prefix, f.points, s), it->second.medianMs);
                SetPath(root, fmt::format("{}.{}.{}.sd_milliseconds", prefix, f.points, s), it->second.sdMs);
            }
            cells.push_back(fmt::format("{:.3g}", f.fragments));
            cells.push_back(f.planes);
            if (withPaper)
                for (const char* s : {"total", "splat", "scatter", "shade", "propagate"}) {
                    StageTiming paper;
                    cells.push_back(PaperTable2(f.points, s, paper) ? TableCell(cell(paper)) : TableCell());
                }
            t.AddRow(cells);
        }
        t.caption = fmt::format(
            "{} frames after one warm-up per n_p; the paper's columns: RTX 4090 (its 'WRP computation' is "
            "splat here). {} x {} SLM.",
            frameRepetitions, options.slm.width, options.slm.height);
        return std::pair{t, frameTimes};
    };
    // The CPU backend's tables always; with --backend vulkan the Vulkan one beside them.
    RunOptions cpuOptions = options;
    cpuOptions.render.backend = RenderBackend::Cpu;
    RunOptions paperOptions = cpuOptions;
    paperOptions.hologram.wrp = WrpMode::Paper;
    auto [table2, frameTimes] = makeTable2(
        "table2", fmt::format("Table 2: per-stage time of one frame, hologram.wrp = {} (median (SD), ms)",
                              cpuOptions.hologram.wrp == WrpMode::Auto ? "\"auto\"" : "as configured"),
        "render", cpuOptions, true);
    auto [table2Paper, paperTimes] = makeTable2(
        "table2_paper", "Table 2 on the paper's single far plane, hologram.wrp = \"paper\" (median (SD), ms)",
        "render_paper", paperOptions, false);
    for (const FrameStageTimes& f : frameTimes)
        row(fmt::format("splat + occlusion, demo scene, n_p {}", f.points),
            fmt::format("{:.3g} fragments/s  ({:.3g} fragments, {})", f.splatFragmentsPerSecond, f.fragments, f.planes));
    // The splat stage's throughput on the largest frame of the paper's sweep, occlusion rays
    // included (its disks are the largest: the kernel's own rate).
    if (!paperTimes.empty()) {
        root["splat"]["fragments_per_second"] = paperTimes.back().splatFragmentsPerSecond;
        root["splat"]["points"] = paperTimes.back().points;
    }

    // Table 5: scattering time per method over n_p.
    std::vector<std::string> methods{"viewports:2", "viewports:3", "viewports:4", "viewports:5", "raycast"};
    std::vector<TableColumn> columns5{{"n_p", "n_p", -1}};
    for (const std::string& m : methods) columns5.push_back({m, m + " ms", -1});
    for (const std::string& m : methods) columns5.push_back({"paper_" + m, "paper " + m, -1});
    ResultTable table5("table5", "Table 5: scattering time per method (median (SD), ms)", columns5);
    std::vector<ScatterTiming> scatter = BenchScatterMethods(options, methods, sweep, repetitions);
    for (int64_t n : sweep) {
        std::vector<TableCell> cells{n};
        for (const std::string& m : methods)
            for (const ScatterTiming& t : scatter)
                if (t.method == m && t.points == n) {
                    cells.push_back(cell(t.time));
                    SetPath(root, fmt::format("scatter.{}.{}.milliseconds", m, n), t.time.medianMs);
                    SetPath(root, fmt::format("scatter.{}.{}.sd_milliseconds", m, n), t.time.sdMs);
                }
        for (const std::string& m : methods) {
            StageTiming paper;
            cells.push_back(PaperTable5(n, m, paper) ? TableCell(cell(paper)) : TableCell());
        }
        table5.AddRow(cells);
    }
    table5.caption = fmt::format(
        "{} runs after one warm-up; viewports:K views at render.gbuffer_scale = {}; paper: RTX 4090.",
        repetitions, options.render.gbufferScale);
    root["tables"]["table2"] = table2.ToJson();
    root["tables"]["table2_paper"] = table2Paper.ToJson();

    // Table 2 on the Vulkan backend: host wall time per stage (splat: preparing, binning and
    // uploading the disks; encode: waiting for the device and reading back) and the device's
    // own time per stage from GPU timestamps.
    std::optional<ResultTable> table2Vulkan;
    if (options.render.backend == RenderBackend::Vulkan) {
        const std::vector<FrameStageTimes> gpuTimes = BenchFrameStages(options, sweep, 1, frameRepetitions);
        const std::string device = gpuTimes.empty() ? std::string() : gpuTimes.front().device;
        root["device"] = device;
        // gpu_scatter, gpu_shade, gpu_project, gpu_occlusion: the primary rays, the shading, the
        // projection and the occlusion rays on the device (render.rays, docs/gpu.md "Rays"),
        // inside the host's scatter, shade, project and occlusion times.
        std::vector<std::string> gpuStages{"total",         "scatter",     "gpu_scatter", "shade",       "gpu_shade",
                                           "project",       "gpu_project", "occlusion",   "gpu_occlusion",
                                           "splat",         "propagate",   "encode",      "gpu_prepare", "gpu_splat",
                                           "gpu_propagate", "gpu_encode",  "gpu_total"};
        std::vector<TableColumn> gpuColumns{{"n_p", "n_p", -1}};
        for (const std::string& s : gpuStages) gpuColumns.push_back({s, s + " ms", -1});
        for (const char* s : {"total", "splat", "propagate"})
            gpuColumns.push_back({std::string("paper_") + s, std::string("paper ") + s, -1});
        table2Vulkan.emplace("table2_vulkan",
                             fmt::format("Table 2 on the Vulkan backend, {} (median (SD), ms)", device), gpuColumns);
        for (const FrameStageTimes& f : gpuTimes) {
            std::vector<TableCell> cells{f.points};
            for (const std::string& s : gpuStages) {
                auto it = f.stages.find(s);
                if (it == f.stages.end()) {
                    cells.push_back(std::monostate{});
                    continue;
                }
                cells.push_back(cell(it->second));
                SetPath(root, fmt::format("render_vulkan.{}.{}.milliseconds", f.points, s), it->second.medianMs);
            }
            for (const char* s : {"total", "splat", "propagate"}) {
                StageTiming paper;
                cells.push_back(PaperTable2(f.points, s, paper) ? TableCell(cell(paper)) : TableCell());
            }
            table2Vulkan->AddRow(cells);
        }
        table2Vulkan->caption = fmt::format(
            "{} frames after one warm-up per n_p on {}; gpu_* from GPU timestamps, the rest host wall time. "
            "{} x {} SLM.",
            frameRepetitions, device, options.slm.width, options.slm.height);
        root["tables"]["table2_vulkan"] = table2Vulkan->ToJson();
    }
    root["tables"]["table5"] = table5.ToJson();

    if (args.json) {
        fmt::print("{}\n", root.Dump());
        return;
    }
    fmt::print("holo bench ({}): {}, {} threads, SIMD {}\n", mode, machine.cpu, ThreadLimit::Current(),
               ActiveSimdTarget());
    for (const std::string& line : table) fmt::print("{}\n", line);
    fmt::print("\n### {}\n\n{}\n", table2.Title(), table2.Markdown());
    fmt::print("### {}\n\n{}\n", table2Paper.Title(), table2Paper.Markdown());
    if (table2Vulkan) fmt::print("### {}\n\n{}\n", table2Vulkan->Title(), table2Vulkan->Markdown());
    fmt::print("### {}\n\n{}", table5.Title(), table5.Markdown());
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
    auto* command = app.add_subcommand("bench", "timing tables on this machine (medians after warm-up)");
    static BenchArgs args;
    AddCommonOptions(command, args.common);
    AddBackendOption(command, args.common);
    auto* quick = command->add_flag("--quick", args.quick, "small sweep (default)");
    command->add_flag("--full", args.full, "the paper's full sweep")->excludes(quick);
    command->add_flag("--json", args.json, "print one JSON document");
    command->add_option("--sweep", args.sweep, "n_p of Table 2 and Table 5 instead of the mode's (e.g. --sweep 4000000)")
        ->delimiter(',')
        ->check(CLI::Range(int64_t(1), int64_t(1) << 32));
    command->add_flag("--save-costs", args.saveCosts,
                      "keep the measured fragment and FFT costs beside the FFT wisdom (frame_costs.json), for "
                      "hologram.wrp = \"auto\"");
    command->add_flag("--plan", args.plan, "measure the run's FFT plans into the wisdom (for propagate.fft_planner = measure)")
        ->excludes(quick);
    command->callback([] {
        if (args.plan)
            RunPlan(args);
        else
            RunBench(args);
    });
}

}  // namespace holo::cli
