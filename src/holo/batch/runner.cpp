#include "holo/batch/runner.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "holo/batch/item.h"
#include "holo/io/file.h"
#include "holo/propagate/asm.h"
#include "holo/util/one_line.h"
#include "holo/util/parallel.h"
#include "holo/util/error.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

double NowSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Items whose folder and manifest entry are complete, and the rest to render.
std::vector<int> PlanItems(const BatchJob& job, const std::string& out, bool verify, std::map<std::string, Json>& entries,
                           int& skipped) {
    std::vector<int> todo;
    skipped = 0;
    for (const BatchItem& item : job.items) {
        auto found = entries.find(item.name);
        if (found != entries.end() && EntryComplete(found->second, job, item, out, verify)) {
            ++skipped;
            continue;
        }
        if (found != entries.end()) entries.erase(found);
        todo.push_back(item.index);
    }
    return todo;
}

}  // namespace

std::unique_ptr<ThreadLimit> LimitThreads(const BatchJob& job, int threads) {
    const int count = threads > 0 ? threads : job.base.render.threads;
    auto limit = std::make_unique<ThreadLimit>(count);
    // Estimated FFT plans (propagate.fft_planner = "estimate", the default) give the same bytes
    // for any thread count, so the FFTs use the process's threads. Measured plans differ with
    // the thread count (docs/propagation.md): under "measure" the FFTs run on one thread in every
    // process, so that the bytes do not depend on how the run was split into processes.
    const bool measured = job.base.propagate.fftPlanner != FftPlanner::Estimate;
    SharedPropagator().Configure(AsmSettings::From(job.base.propagate, measured ? 1 : count));
    return limit;
}

BatchCoordinator::BatchCoordinator(const BatchJob& job, const BatchRunOptions& options, int ranks)
    : job_(job), options_(options), ranks_(ranks), startSeconds_(NowSeconds()) {
    if (!options.dryRun) {
        CreateOutputDirectory(options.out);
        RemoveStaleItemStaging(options.out);
    }
    entries_ = fs::is_directory(options.out) ? ReadManifestEntries(options.out) : std::map<std::string, Json>{};
    todo_ = PlanItems(job, options.out, options.verify, entries_, skipped_);
}

std::optional<int> BatchCoordinator::NextItem() {
    std::lock_guard lock(mutex_);
    if (next_ >= todo_.size()) return std::nullopt;
    return todo_[next_++];
}

void BatchCoordinator::Completed(int index, const ItemRecord& record, const std::string& worker) {
    std::lock_guard lock(mutex_);
    const BatchItem& item = job_.items[std::size_t(index)];
    Json entry = ManifestEntry(job_, item, record, worker);
    AppendJournal(options_.out, entry);
    entries_[item.name] = entry;
    ++done_;
    fmt::print(stderr, "holo batch: [{}/{}] {} {:.2f} s ({})\n", done_, todo_.size(), item.name,
               record.timings.totalMs / 1e3, worker);
}

void BatchCoordinator::Failed(int index, const std::string& error, const std::string& worker) {
    std::lock_guard lock(mutex_);
    const BatchItem& item = job_.items[std::size_t(index)];
    failures_.push_back(fmt::format("{}: {}", item.name, OneLine(error)));
    fmt::print(stderr, "holo batch: item {} failed ({}): {}\n", item.name, worker, OneLine(error));
}

int BatchCoordinator::Finish() {
    std::lock_guard lock(mutex_);
    Json run = Json::MakeObject();
    run["ranks"] = ranks_;
    run["rendered"] = done_;
    run["skipped"] = skipped_;
    run["wall_seconds"] = NowSeconds() - startSeconds_;
    Json failed = Json::MakeArray();
    for (const std::string& f : failures_) failed.Push(f);
    run["failed"] = failed;
    WriteManifest(options_.out, job_, entries_, run);
    const double seconds = NowSeconds() - startSeconds_;
    fmt::print("{}: {} item(s) rendered, {} already complete, {} failed, {:.1f} s ({:.3f} items/s)\n", options_.out,
               done_, skipped_, failures_.size(), seconds, seconds > 0 ? done_ / seconds : 0.0);
    if (!failures_.empty()) {
        fmt::print(stderr, "holo batch: {} item(s) failed (first: {}); rerun the same command to render what is missing\n",
                   failures_.size(), failures_.front());
        return 1;
    }
    return 0;
}

ItemOutcome RenderItemSafely(const BatchJob& job, int index, const std::string& outDir) {
    ItemOutcome outcome;
    try {
        outcome.record = RenderBatchItem(job, job.items[std::size_t(index)], outDir);
    } catch (const std::bad_alloc&) {
        outcome.error = "out of memory";
    } catch (const std::exception& e) {
        outcome.error = e.what();
    }
    return outcome;
}

int RunBatchSerial(const BatchJob& job, const BatchRunOptions& options) {
    if (options.dryRun) return DryRunBatch(job, options, 1);
    BatchCoordinator coordinator(job, options, 1);
    while (std::optional<int> index = coordinator.NextItem()) {
        ItemOutcome outcome = RenderItemSafely(job, *index, options.out);
        if (outcome.record) coordinator.Completed(*index, *outcome.record, "rank 0");
        else coordinator.Failed(*index, outcome.error, "rank 0");
    }
    return coordinator.Finish();
}

int DryRunBatch(const BatchJob& job, const BatchRunOptions& options, int ranks) {
    BatchCoordinator coordinator(job, options, ranks);
    std::vector<bool> todo(job.items.size(), false);
    std::optional<int> first;
    while (std::optional<int> index = coordinator.NextItem()) {
        todo[std::size_t(*index)] = true;
        if (!first) first = index;
    }
    for (const BatchItem& item : job.items)
        fmt::print("{:>6} {}  {}  seed {}  n_h {}{}\n", item.index, item.name, todo[std::size_t(item.index)] ? "render" : "done  ",
                   item.options.render.seed, item.options.render.frames,
                   item.animation >= 0 ? fmt::format("  t = {:.4f} s", item.time) : std::string());
    if (!first) {
        fmt::print("{} item(s), all complete in {}\n", job.items.size(), options.out);
        return 0;
    }
    // The first item to render, measured in a scratch folder that is removed again.
    const fs::path scratch = fs::temp_directory_path() / fmt::format("holo-batch-dry-run-{}", long(::getpid()));
    CreateOutputDirectory(scratch.string());
    ItemOutcome outcome = RenderItemSafely(job, *first, scratch.string());
    std::error_code ec;
    fs::remove_all(scratch, ec);
    if (!outcome.record) ThrowInput("{}: {}", job.items[std::size_t(*first)].name, OneLine(outcome.error));
    const double seconds = outcome.record->timings.totalMs / 1e3;
    const int count = coordinator.Todo();
    fmt::print("{} item(s) to render, {} complete; first item {:.2f} s: about {:.1f} s for all on {} rank(s)\n", count,
               coordinator.Skipped(), seconds, seconds * count / ranks, ranks);
    return 0;
}

int LauncherRanks() {
    // OpenMPI's mpirun, PMI-1/2 launchers (MPICH's, srun --mpi=pmi2), and srun with PMIx.
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
        if (const char* v = std::getenv(name); v && *v) return std::max(1, std::atoi(v));
    if (const char* rank = std::getenv("PMIX_RANK"); rank && *rank)
        if (const char* v = std::getenv("SLURM_NTASKS"); v && *v) return std::max(1, std::atoi(v));
    return 1;
}


}  // namespace holo
