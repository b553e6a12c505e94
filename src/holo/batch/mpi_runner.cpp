// The MPI run of docs/batch.md: rank 0 hands out items to whoever asks and writes the manifest;
// every rank renders. Only the calling thread of each rank talks MPI (MPI_THREAD_FUNNELED): rank
// 0's own items render on a second thread, so that its main thread keeps answering requests.
// Waiting is polling with short sleeps, never a blocking receive, which OpenMPI implements as a
// busy loop that would take a core from the renderers.
#include "holo/batch/runner.h"

#if HOLO_MPI

#define OMPI_SKIP_MPICXX 1  // the C API only: no C++ bindings
#include <mpi.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "holo/util/error.h"
#include "holo/util/parallel.h"

namespace holo {

namespace {

// Worker to rank 0: "ready" or a result; rank 0 to worker: the next item (-1: none left).
constexpr int kTagMessage = 1;
constexpr int kTagAssign = 2;

void Sleep() { std::this_thread::sleep_for(std::chrono::microseconds(500)); }

// Waits for a message with `tag` from `source` (any with MPI_ANY_SOURCE) without busy-waiting.
MPI_Status Wait(int source, int tag) {
    MPI_Status status;
    for (int flag = 0;; Sleep()) {
        MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &status);
        if (flag) return status;
    }
}

std::string ReceiveText(const MPI_Status& probed) {
    int count = 0;
    MPI_Get_count(&probed, MPI_CHAR, &count);
    std::string text(std::size_t(count), '\0');
    MPI_Recv(text.data(), count, MPI_CHAR, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return text;
}

void SendText(const std::string& text, int tag) {
    MPI_Send(text.data(), int(text.size()), MPI_CHAR, 0, tag, MPI_COMM_WORLD);
}

// A worker's message: {"ready": true} or {"index": i, "record": {...}} or {"index": i, "error": "..."}.
std::string OutcomeText(int index, const ItemOutcome& outcome) {
    Json message = Json::MakeObject();
    message["index"] = index;
    if (outcome.record) message["record"] = RecordJson(*outcome.record);
    else message["error"] = outcome.error;
    return message.Dump(0);
}

int RunWorker(const BatchJob& job, const BatchRunOptions& options) {
    Json ready = Json::MakeObject();
    ready["ready"] = true;
    SendText(ready.Dump(0), kTagMessage);
    while (true) {
        Wait(0, kTagAssign);
        int index = -1;
        MPI_Recv(&index, 1, MPI_INT, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (index < 0) return 0;
        SendText(OutcomeText(index, RenderItemSafely(job, index, options.out)), kTagMessage);
    }
}

// Rank 0's answer to one worker message: record a result, then assign the next item.
bool Serve(BatchCoordinator& coordinator, const MPI_Status& probed) {
    const int rank = probed.MPI_SOURCE;
    const std::string worker = fmt::format("rank {}", rank);
    const std::string text = ReceiveText(probed);
    const Json message = Json::Parse(text, worker);
    if (const Json* index = message.Find("index"); index && index->IsNumber()) {
        const int i = int(index->AsDouble());
        if (const Json* record = message.Find("record")) coordinator.Completed(i, RecordFromJson(*record, worker), worker);
        else if (const Json* error = message.Find("error"); error && error->IsString())
            coordinator.Failed(i, error->AsString(), worker);
    }
    std::optional<int> next = coordinator.NextItem();
    int assign = next.value_or(-1);
    MPI_Send(&assign, 1, MPI_INT, rank, kTagAssign, MPI_COMM_WORLD);
    return next.has_value();
}

int RunRankZero(const BatchJob& job, const BatchRunOptions& options, int ranks) {
    BatchCoordinator coordinator(job, options, ranks);
    std::thread local([&] {
        while (std::optional<int> index = coordinator.NextItem()) {
            ItemOutcome outcome = RenderItemSafely(job, *index, options.out);
            if (outcome.record) coordinator.Completed(*index, *outcome.record, "rank 0");
            else coordinator.Failed(*index, outcome.error, "rank 0");
        }
    });
    int active = ranks - 1;
    while (active > 0)
        if (!Serve(coordinator, Wait(MPI_ANY_SOURCE, kTagMessage))) --active;
    local.join();
    return coordinator.Finish();
}

// A default thread count per rank: the cores shared among the ranks on this node.
int ThreadsPerRank(int threads) {
    if (threads > 0) return threads;
    int local = 1;
    if (const char* v = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE"); v && *v) local = std::max(1, std::atoi(v));
    else if (const char* v = std::getenv("SLURM_NTASKS_PER_NODE"); v && *v) local = std::max(1, std::atoi(v));
    const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
    return int(std::max(1L, cores / local));
}

}  // namespace

bool MpiBuilt() { return true; }

int RunBatchMpi(const std::string& jobPath, const std::vector<std::string>& sets, const BatchRunOptions& options,
                int threads) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    std::optional<BatchJob> job;
    try {
        // Every rank expands the same job: a bad job fails on all of them alike, before any file.
        job = LoadBatchJob(jobPath, sets);
    } catch (const InputError& e) {
        MPI_Finalize();
        if (rank == 0) throw;
        return 2;
    }
    int status = 0;
    try {
        auto limit = LimitThreads(*job, ThreadsPerRank(threads > 0 ? threads : job->base.render.threads));
        if (options.dryRun) status = rank == 0 ? DryRunBatch(*job, options, ranks) : 0;
        else if (ranks == 1) status = RunBatchSerial(*job, options);
        else status = rank == 0 ? RunRankZero(*job, options, ranks) : RunWorker(*job, options);
    } catch (const std::exception& e) {
        // A rank that cannot go on (not an item's failure, which is reported and survived): the
        // others would wait for it, so the run ends here.
        const bool input = dynamic_cast<const InputError*>(&e) != nullptr;
        fmt::print(stderr, "holo batch: rank {}: {}\n", rank, e.what());
        if (ranks > 1) MPI_Abort(MPI_COMM_WORLD, input ? 2 : 1);
        MPI_Finalize();
        return input ? 2 : 1;
    }
    MPI_Finalize();
    return status;
}

}  // namespace holo

#else  // no MPI: the serial run only

#include "holo/util/error.h"

namespace holo {

bool MpiBuilt() { return false; }

int RunBatchMpi(const std::string&, const std::vector<std::string>&, const BatchRunOptions&, int) {
    ThrowInput("holo batch: started by an MPI launcher with {} ranks, but this holo was built without MPI "
               "(install libopenmpi-dev, scripts/install-deps.sh --test, and reconfigure)",
               LauncherRanks());
}

}  // namespace holo

#endif  // HOLO_MPI
