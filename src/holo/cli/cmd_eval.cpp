// `holo eval [CONFIG] [--quick|--full] --out DIR [--only NAME,...] [--no-plots] [--set ...]`: the
// paper's experiments (Tables 1, 3, 4; Figures 4 to 9) in simulation, written to DIR as tables
// (markdown, CSV, JSON), images, plots and report.md. Sizes: --quick (default) runs a miniature
// at a quarter of the SLM's size within minutes on two cores; --full the paper's grid at the
// configured size; [eval] keys of CONFIG or --set eval.key=value change either (docs/evaluation.md).
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "holo/cli/cli.h"
#include "holo/io/cleanup.h"
#include "holo/pipeline/sources.h"
#include "holo/eval/eval_options.h"
#include "holo/eval/evaluation.h"
#include "holo/io/file.h"
#include "holo/pipeline/render.h"
#include "holo/propagate/asm.h"
#include "holo/util/config.h"
#include "holo/util/error.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace fs = std::filesystem;

namespace {

struct EvalArgs {
    CommonArgs common;
    bool quick = false;
    bool full = false;
    std::string out;
    std::string only;
    bool noPlots = false;
};

std::string ShellQuote(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

// A python3 that has matplotlib, or "".
std::string FindPlotPython() {
    for (const char* python : {"/usr/bin/python3", "python3"}) {
        std::string probe = fmt::format("{} -c 'import matplotlib, numpy' >/dev/null 2>&1", python);
        if (std::system(probe.c_str()) == 0) return python;
    }
    return "";
}

std::string PlotScript() {
    if (const char* dir = std::getenv("HOLO_SCRIPTS_DIR"); dir && *dir)
        return (fs::path(dir) / "plot_eval.py").string();
    return (fs::path(HOLO_SOURCE_DIR) / "scripts" / "plot_eval.py").string();
}

// The largest frame any experiment renders (the miniature SLM with the most points of any
// sweep) and its reconstructions, checked before DIR is created (docs/robustness.md).
void CheckEvalMemory(const RunOptions& options, const EvalOptions& eval) {
    RunOptions largest = MiniatureOptions(options, eval);
    int64_t paperPoints = std::max({eval.convergedPoints, eval.radiusPoints, eval.viewportPoints, eval.channelPoints,
                                    eval.offAxisPoints, eval.depthPoints});
    for (int64_t n : eval.points) paperPoints = std::max(paperPoints, n);
    largest.render.points = ScaledPoints(paperPoints, eval);
    CheckMemoryNeed(double(EstimateFrameBytes(largest)) + EstimateReconstructBytes(largest, 1, 2),
                    fmt::format("eval.slm_scale = {} ({} x {}) with eval.points_scale = {} ({} points)", eval.slmScale,
                                largest.slm.width, largest.slm.height, eval.pointsScale, largest.render.points));
}

void RunEval(const EvalArgs& args) {
    Config config = args.common.configPath.empty() ? Config() : Config::FromFile(args.common.configPath);
    for (const std::string& s : args.common.sets) config.Set(s);
    if (args.common.threads > 0) config.Set(fmt::format("render.threads={}", args.common.threads));
    if (!args.only.empty()) {
        std::string list = "[";
        size_t start = 0;
        while (true) {
            size_t comma = args.only.find(',', start);
            std::string name =
                args.only.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
            list += (list.size() > 1 ? ", " : "") + TomlQuote(name);
            if (comma == std::string::npos) break;
            start = comma + 1;
        }
        config.Set("eval.experiments=" + list + "]");
    }
    RunOptions options = ParseRunOptions(config);
    EvalOptions eval = ParseEvalOptions(config, args.full);
    if (args.noPlots) eval.plots = false;
    config.CheckAllRead();
    CheckEvalMemory(options, eval);
    ThreadLimit threads(options.render.threads);
    SharedPropagator().Configure(AsmSettings::From(options.propagate, options.render.threads));

    // All or nothing: everything goes to a staging folder inside DIR, moved into place at the end.
    CreateOutputDirectory(args.out);
    const fs::path staging = fs::path(args.out) / fmt::format(".holo-eval-staging-{}", getpid());
    fs::remove_all(staging);
    fs::create_directories(staging);
    RegisterPartial(staging.string(), PartialKind::Staging);  // removed on SIGINT / SIGTERM too
    struct Unregister {
        std::string path;
        ~Unregister() { UnregisterPartial(path); }
    } unregister{staging.string()};
    try {
        std::string command = "holo eval";
        if (!args.common.configPath.empty()) command += " " + args.common.configPath;
        command += args.full ? " --full" : " --quick";
        if (!args.only.empty()) command += " --only " + args.only;
        for (const std::string& s : args.common.sets) command += " --set " + s;
        command += " --out " + args.out;

        EvalResults results = RunEvaluation(options, eval, staging.string(), [](const std::string& line) {
            fmt::print(stderr, "eval: {}\n", line);
        });
        // Tables first (the plots read eval.json), then plots, then the report that shows them.
        WriteEvalOutputs(results, staging.string(), command, false);
        bool havePlots = false;
        if (eval.plots) {
            std::string python = FindPlotPython();
            if (python.empty()) {
                fmt::print(stderr,
                           "eval: no plots: python3 with matplotlib not found (scripts/install-deps.sh); "
                           "tables are complete\n");
            } else {
                std::string run = fmt::format("{} {} {} >&2", python, ShellQuote(PlotScript()),
                                              ShellQuote(staging.string()));
                havePlots = std::system(run.c_str()) == 0;
                if (!havePlots)
                    fmt::print(stderr, "eval: the plot script failed; tables and images are complete\n");
            }
        }
        if (havePlots) WriteEvalOutputs(results, staging.string(), command, true);
        for (const auto& entry : fs::directory_iterator(staging)) {
            fs::path target = fs::path(args.out) / entry.path().filename();
            fs::remove_all(target);
            fs::rename(entry.path(), target);
        }
        fs::remove_all(staging);
        for (const ResultTable& t : results.tables) fmt::print("\n### {}\n\n{}", t.Title(), t.Markdown());
        fmt::print("\n{}: report.md, eval.json, tables/, images/{}\n", args.out,
                   havePlots ? ", plots/, figures/" : "");
    } catch (...) {
        std::error_code ec;
        fs::remove_all(staging, ec);
        throw;
    }
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
    auto* command = app.add_subcommand(
        "eval", "the paper's quality experiments in simulation (tables, plots, image grids)");
    static EvalArgs args;
    AddCommonOptions(command, args.common);
    AddBackendOption(command, args.common);
    auto* quick = command->add_flag("--quick", args.quick,
                                    "miniature at 1/4 of the SLM, reduced grid, minutes (default)");
    command
        ->add_flag("--full", args.full,
                   "the paper's grid at the configured SLM size (hours on a small machine)")
        ->excludes(quick);
    command->add_option("--out", args.out, "output directory")->required();
    command->add_option("--only", args.only,
                        "experiments to run: table1,table3,table4,fig5,fig6,fig7 (eval.experiments)");
    command->add_flag("--no-plots", args.noPlots,
                      "skip the matplotlib plots and image grids (eval.plots = false)");
    command->callback([] { RunEval(args); });
}

}  // namespace holo::cli
