// Running a batch job (docs/batch.md): serially on one machine, or spread over the ranks of an
// MPI run, with the same files either way. Rank 0 owns the plan and the manifest: it hands out
// items one at a time to whoever asks (rank 0's own worker thread included), records each
// finished item in the journal and writes manifest.json at the end. Every rank writes its own
// items' folders.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "holo/batch/job.h"
#include "holo/batch/manifest.h"

namespace holo {

struct BatchRunOptions {
    std::string out;      // the output directory
    bool dryRun = false;  // list the items and estimate the time; write nothing
    bool verify = false;  // re-hash the files of items an earlier run finished
};

class ThreadLimit;

// Limits this process to `threads` (0: render.threads of the job, whose 0 is all cores) for
// the renderers and the FFTs; the limit holds while the returned object lives.
std::unique_ptr<ThreadLimit> LimitThreads(const BatchJob& job, int threads);

// The plan and the manifest of a run, shared by the threads of rank 0.
class BatchCoordinator {
  public:
    // Reads what an earlier run left in options.out (creating it), removes stale staging
    // folders, and plans the items still to render.
    BatchCoordinator(const BatchJob& job, const BatchRunOptions& options, int ranks);

    // The next item to render, or none when all are handed out.
    std::optional<int> NextItem();
    void Completed(int index, const ItemRecord& record, const std::string& worker);
    void Failed(int index, const std::string& error, const std::string& worker);
    // Writes manifest.json and prints the summary; returns the exit status (0, or 1 when an
    // item failed).
    int Finish();

    int Todo() const { return int(todo_.size()); }
    int Skipped() const { return skipped_; }

  private:
    const BatchJob& job_;
    BatchRunOptions options_;
    int ranks_;
    std::mutex mutex_;
    std::map<std::string, Json> entries_;
    std::vector<int> todo_;
    std::size_t next_ = 0;
    int skipped_ = 0, done_ = 0;
    std::vector<std::string> failures_;
    double startSeconds_ = 0;
};

// The item's record, or the error that stopped it (the message, one line).
struct ItemOutcome {
    std::optional<ItemRecord> record;
    std::string error;
};
ItemOutcome RenderItemSafely(const BatchJob& job, int index, const std::string& outDir);

// One process: every item in turn. Returns the exit status.
int RunBatchSerial(const BatchJob& job, const BatchRunOptions& options);

// --dry-run: lists the items (done or to render) and the time estimated from rendering the
// first one to render into a temporary folder. `ranks`: the processes that would share them.
int DryRunBatch(const BatchJob& job, const BatchRunOptions& options, int ranks);

// Under mpirun (or srun): whether this process is one of several ranks, from the launcher's
// environment, and whether this holo can run them (HOLO_MPI).
int LauncherRanks();
bool MpiBuilt();
// The MPI run (HOLO_MPI builds only): the job loaded by every rank. Returns this rank's exit
// status (rank 0's is the run's).
int RunBatchMpi(const std::string& jobPath, const std::vector<std::string>& sets, const BatchRunOptions& options,
                int threads);

}  // namespace holo
