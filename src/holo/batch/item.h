// Rendering one batch item into its folder (docs/batch.md "Outputs"): the files go to a hidden
// folder beside it, renamed into place only when all are written, so that an item's folder is
// complete or absent whatever stops the run. Then every file is hashed for the manifest.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "holo/batch/job.h"
#include "holo/util/json.h"

namespace holo {

struct ItemFile {
    std::string name;  // inside the item's folder
    uint64_t bytes = 0;
    std::string sha256;
};

struct ItemTimings {
    double renderMs = 0, writeMs = 0, hashMs = 0, totalMs = 0;
};

struct ItemRecord {
    std::vector<ItemFile> files;  // sorted by name
    ItemTimings timings;
};

// The folder of an item inside the output directory.
std::string ItemFolder(const std::string& outDir, const BatchItem& item);

// Renders `item` of `job` into ItemFolder(outDir, item), replacing what was there. Throws
// InputError (bad input the job could not check up front, such as a scene assimp refuses)
// or another exception; either way nothing of the item is left.
ItemRecord RenderBatchItem(const BatchJob& job, const BatchItem& item, const std::string& outDir);

// Removes the hidden staging folders of items that a killed run left in `outDir`.
void RemoveStaleItemStaging(const std::string& outDir);

// What went into an item (its inputs: the part of a manifest entry that a rerun must match).
Json ItemInputs(const BatchJob& job, const BatchItem& item);

}  // namespace holo
