#include "holo/cli/commands.h"

#include <cstdio>
#include <exception>
#include <utility>

#include <fmt/core.h>

#include "holo/cli/cli.h"
#include "holo/io/cleanup.h"
#include "holo/scene/import_guard.h"
#include "holo/util/limits.h"
#include "holo/util/error.h"
#include "holo/util/one_line.h"

namespace holo::cli {

namespace {

// One line, no trailing newline inside: messages from libraries may span lines.
std::string MessageLine(std::string message) {
    message = OneLine(std::move(message));
    while (!message.empty() && message.back() == ' ') message.pop_back();
    return message;
}

}  // namespace

int Main(int argc, char** argv) {
    // Ctrl-C or a kill (SIGTERM) must not leave staging files behind (DESIGN.md contract).
    InstallPartialCleanupOnSignals();
    // A crash or hang inside the scene importer: one line naming the file, exit status 2.
    EnableImportGuard(kImportSeconds);
    CLI::App app{"holo: phase-only holograms for spatial light modulators, rendered from 3D scenes", "holo"};
    app.set_version_flag("--version", std::string("holo ") + HOLO_VERSION);
    app.require_subcommand(1);
    app.failure_message([](const CLI::App*, const CLI::Error& e) { return std::string(e.what()) + "\n"; });
    AddInfoCommand(app);
    AddFieldCommand(app);
    AddReconstructCommand(app);
    AddRenderCommand(app);
    AddPointsCommand(app);
    AddEvalCommand(app);
    AddBenchCommand(app);
    AddViewCommand(app);
    AddSlmCommand(app);
    AddBatchCommand(app);
    if (argc > 1 && argv[1][0] != '-') {
        std::string name = argv[1];
        bool known = false;
        std::string names;
        for (const CLI::App* sub : app.get_subcommands({})) {
            known |= sub->get_name() == name;
            names += (names.empty() ? "" : ", ") + sub->get_name();
        }
        if (!known) {
            fmt::print(stderr, "holo: unknown command '{}' (commands: {})\n", name, names);
            return 2;
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        fmt::print(stderr, "holo: {}\n", MessageLine(e.what()));
        return 2;
    } catch (const ExitStatus& e) {
        return e.status;
    } catch (const InputError& e) {
        fmt::print(stderr, "holo: {}\n", MessageLine(e.what()));
        return 2;
    } catch (const std::bad_alloc&) {
        fmt::print(stderr, "holo: out of memory\n");
        return 1;
    } catch (const std::exception& e) {
        fmt::print(stderr, "holo: {}\n", MessageLine(e.what()));
        return 1;
    }
    return 0;
}

void AddCommonOptions(CLI::App* command, CommonArgs& args, bool withConfigPositional) {
    if (withConfigPositional) command->add_option("config", args.configPath, "TOML configuration file");
    command->add_option("--set", args.sets, "override a configuration key: table.key=value (repeatable)")
        ->take_all()
        ->allow_extra_args(false);
    command->add_option("--threads", args.threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    command->add_flag("--stats", args.stats, "print per-stage timers and counters");
}

void AddBackendOption(CLI::App* command, CommonArgs& args) {
    command->add_option("--backend", args.backend, "where splat, propagation and encoding run: cpu | vulkan (render.backend)");
}

RunOptions LoadRunOptions(const CommonArgs& args, const std::vector<std::string>& shortcuts) {
    Config config = args.configPath.empty() ? Config() : Config::FromFile(args.configPath);
    if (!args.backend.empty()) config.Set("render.backend=" + TomlQuote(args.backend));
    for (const std::string& s : shortcuts) config.Set(s);
    for (const std::string& s : args.sets) config.Set(s);
    if (args.threads > 0) config.Set(fmt::format("render.threads={}", args.threads));
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

void AddSourceOptions(CLI::App* command, SourceArgs& args) {
    AddCommonOptions(command, args.common);
    AddBackendOption(command, args.common);
    command->add_option("--scene", args.scene, "scene file (glTF, OBJ, PLY, COLLADA); default: the demo scene");
    command->add_option("--points", args.points, "n_p, points per frame (render.points)");
    command->add_option("--frames", args.frames, "n_h, time-multiplexed frames (render.frames)");
    command->add_option("--seed", args.seed, "random seed (render.seed)");
    command->add_option("--scatter", args.scatter,
                        "raycast | gbuffer | viewports:K | surface (render.scatter)");
    command->add_option("--radius-scale", args.radiusScale, "r of Eq. 5 (hologram.radius_scale)");
    command->add_option("--input", args.input,
                        "a hologram-space PLY point cloud (or 'builtin') instead of a scene");
}

RunOptions LoadSourceOptions(const SourceArgs& args) {
    std::vector<std::string> shortcuts;
    if (!args.scene.empty()) shortcuts.push_back("scene.file=" + TomlQuote(args.scene));
    if (!args.points.empty()) shortcuts.push_back("render.points=" + args.points);
    if (!args.frames.empty()) shortcuts.push_back("render.frames=" + args.frames);
    if (!args.seed.empty()) shortcuts.push_back("render.seed=" + args.seed);
    if (!args.scatter.empty()) shortcuts.push_back("render.scatter=" + TomlQuote(args.scatter));
    if (!args.radiusScale.empty()) shortcuts.push_back("hologram.radius_scale=" + args.radiusScale);
    return LoadRunOptions(args.common, shortcuts);
}

}  // namespace holo::cli
