// manifest.json of a batch run (docs/batch.md "Manifest"): per item its inputs, seed, files with
// their SHA-256 and timings, in item order. While a run goes on, rank 0 appends each finished
// item's entry to a journal beside it (one line each); the manifest is written from the journal
// at the end, and a rerun reads both, so a killed run loses no finished item.
#pragma once

#include <map>
#include <string>

#include "holo/batch/item.h"
#include "holo/batch/job.h"
#include "holo/util/json.h"

namespace holo {

constexpr const char* kManifestName = "manifest.json";
constexpr const char* kJournalName = ".manifest-journal";

// The entry of a finished item; `worker` names who rendered it ("rank 1"), kept with the timings.
Json ManifestEntry(const BatchJob& job, const BatchItem& item, const ItemRecord& record, const std::string& worker);

// An ItemRecord as JSON and back (how an MPI worker sends it to rank 0).
Json RecordJson(const ItemRecord& record);
ItemRecord RecordFromJson(const Json& json, const std::string& where);

// The entries of an earlier run in `outDir` (manifest.json, then the journal), by item name;
// malformed entries and a torn last journal line are skipped (their items render again).
std::map<std::string, Json> ReadManifestEntries(const std::string& outDir);

// Whether `entry` describes `item` as the job asks for it now and its folder holds every file
// listed, with its size (and, with `verify`, its SHA-256).
bool EntryComplete(const Json& entry, const BatchJob& job, const BatchItem& item, const std::string& outDir, bool verify);

// Appends an entry to the journal, one line.
void AppendJournal(const std::string& outDir, const Json& entry);

// Writes manifest.json atomically: the job, `entries` in item order, and `run` (ranks, wall
// time, failures); then removes the journal.
void WriteManifest(const std::string& outDir, const BatchJob& job, const std::map<std::string, Json>& entries,
                   const Json& run);

}  // namespace holo
