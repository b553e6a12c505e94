// Shared pieces of the `holo` subcommands: the options every command takes (CONFIG, --set,
// --threads, --stats) and how they become one RunOptions.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <utility>
#include <vector>

#include "holo/core/options.h"
#include "holo/util/config.h"

namespace holo::cli {

struct CommonArgs {
    std::string configPath;             // optional TOML file
    std::vector<std::string> sets;      // --set table.key=value, in order
    int threads = 0;                    // 0: all cores
    bool stats = false;
    std::string backend;                // --backend cpu|vulkan (render.backend); empty: the config's
};

// Adds --backend cpu|vulkan (render.backend) to a subcommand that renders.
void AddBackendOption(CLI::App* command, CommonArgs& args);

// Adds [CONFIG] --set --threads --stats to a subcommand.
void AddCommonOptions(CLI::App* command, CommonArgs& args, bool withConfigPositional = true);

// Loads CONFIG (when given), applies `shortcuts` (the command's own flags, as key=value, after
// the file) and then every --set, parses RunOptions and rejects unknown keys.
RunOptions LoadRunOptions(const CommonArgs& args, const std::vector<std::string>& shortcuts = {});

// The flags of the commands that render (render, view, slm): a scene and its sampling, or a
// hologram-space point cloud.
struct SourceArgs {
    CommonArgs common;
    std::string scene, points, frames, seed, scatter, radiusScale;
    std::string input;  // FILE.ply or "builtin": hologram-space points instead of a scene
};

// Adds the common options and --scene --points --frames --seed --scatter --radius-scale --input.
void AddSourceOptions(CLI::App* command, SourceArgs& args);

// LoadRunOptions with the source flags as shortcuts (the same keys as their --set forms).
RunOptions LoadSourceOptions(const SourceArgs& args);

// Thrown by a command that has reported its own outcome and ends with `status` (holo batch: 1
// when an item failed).
struct ExitStatus {
    int status;
    explicit ExitStatus(int s) : status(s) {}
};

// Subcommand registration; each lives in its own cmd_*.cpp.
void AddInfoCommand(CLI::App& app);
void AddFieldCommand(CLI::App& app);
void AddReconstructCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddPointsCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddBenchCommand(CLI::App& app);
void AddViewCommand(CLI::App& app);  // and AddSlmCommand: cmd_view.cpp
void AddSlmCommand(CLI::App& app);
void AddBatchCommand(CLI::App& app);  // cmd_batch.cpp

}  // namespace holo::cli
