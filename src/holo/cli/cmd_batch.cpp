// `holo batch JOB.toml --out DIR [--dry-run] [--verify] [--threads N] [--set key=value]...`:
// renders a job's items (scenes x views, docs/batch.md) into DIR/<item>/ and writes
// DIR/manifest.json; a rerun skips the items already complete. Under `mpirun -np N` (or srun)
// the same command spreads the items over the ranks.
#include <fmt/core.h>

#include "holo/batch/job.h"
#include "holo/batch/runner.h"
#include "holo/cli/cli.h"
#include "holo/util/parallel.h"

namespace holo::cli {

namespace {

struct BatchArgs {
    std::string job;
    std::string out;
    std::vector<std::string> sets;
    int threads = 0;
    bool dryRun = false;
    bool verify = false;
};

int RunBatch(const BatchArgs& args) {
    BatchRunOptions options;
    options.out = args.out;
    options.dryRun = args.dryRun;
    options.verify = args.verify;
    // Several ranks: the MPI run (refused with exit 2 by a holo built without MPI).
    if (LauncherRanks() > 1) return RunBatchMpi(args.job, args.sets, options, args.threads);
    const BatchJob job = LoadBatchJob(args.job, args.sets);
    auto limit = LimitThreads(job, args.threads);
    return RunBatchSerial(job, options);
}

}  // namespace

void AddBatchCommand(CLI::App& app) {
    auto* command = app.add_subcommand("batch", "render a job of many holograms (videos, datasets), serially or under mpirun");
    static BatchArgs args;
    command->add_option("job", args.job, "job file (TOML, docs/batch.md)")->required();
    command->add_option("--out", args.out, "output directory (one folder per item, manifest.json)")->required();
    command->add_option("--set", args.sets, "override a key of the job: table.key=value (repeatable)")
        ->take_all()
        ->allow_extra_args(false);
    command->add_option("--threads", args.threads, "threads per process (0: render.threads; under MPI the node's cores over its ranks)")
        ->check(CLI::Range(0, 1024));
    command->add_flag("--dry-run", args.dryRun, "list the items and estimate the time from the first; write nothing");
    command->add_flag("--verify", args.verify, "re-hash the files of items already complete before skipping them");
    command->callback([] {
        if (int status = RunBatch(args); status != 0) throw ExitStatus(status);
    });
}

}  // namespace holo::cli
