// A batch job (docs/batch.md): the base configuration, the scenes, their views and what to
// write per item, read from one strict TOML file and expanded into items. Expansion is a pure
// function of the file: every rank of an MPI run expands the same items in the same order, and
// an item's seed comes from its name, never from who renders it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "holo/batch/camera_path.h"
#include "holo/core/options.h"

namespace holo {

// What each item writes (docs/batch.md "Outputs").
struct BatchOutputs {
    bool phase = true;         // phase_{r,g,b}_NNN.png
    bool packedRgb = true;     // phase_rgb_NNN.png
    bool channelPower = true;  // channel_power.json
    bool fields = false;       // field_{r,g,b}_NNN.npy
    bool config = true;        // holo.toml, the item's resolved configuration
    bool pinholeExr = false;   // pinhole_rgb.exr, pinhole_depth.exr
    bool pinholeNpy = false;   // pinhole_rgb.npy, pinhole_depth.npy
    std::vector<double> focus;  // reconstructions at these distances from the SLM, metres
    bool reconstructionPng = true, reconstructionExr = false, reconstructionNpy = false;
};

enum class SeedRule { PerItem, Same };

struct BatchItem {
    int index = 0;
    std::string name;       // its folder: "<scene>_<view>", zero-padded
    std::string scene;      // the scene's name in the job
    int view = 0;           // the view's number within its scene
    std::optional<ViewCamera> camera;
    int animation = -1;     // the scene file's animation number; -1 none
    double time = 0.0;      // seconds into the animation (and along the camera path)
    RunOptions options;     // the base with this item's scene, camera, seed and n_h
};

struct BatchJob {
    std::string source;  // the job file
    RunOptions base;
    BatchOutputs outputs;
    SeedRule seeds = SeedRule::PerItem;
    double fps = 60.0;
    std::vector<BatchItem> items;
};

// Reads and expands a job file (`sets`: --set overrides, applied before reading). Throws
// InputError naming the file and key on any problem: an unknown key, a missing scene file, an
// empty camera path, a view count that disagrees with the animation's, duplicate names.
BatchJob LoadBatchJob(const std::string& path, const std::vector<std::string>& sets = {});

// The seed of an item: the base seed mixed with a hash of the item's name (SeedRule::PerItem),
// below 10^18 so that it reads back exactly from TOML and from the manifest's JSON.
uint64_t ItemSeed(uint64_t baseSeed, const std::string& itemName);

}  // namespace holo
