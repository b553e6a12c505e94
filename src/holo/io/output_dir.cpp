#include "holo/io/output_dir.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <filesystem>
#include <system_error>

#include "holo/io/cleanup.h"
#include "holo/io/file.h"
#include "holo/util/error.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kStagingPrefix = ".holo-partial-";

// Staging folders of processes that no longer run (killed with SIGKILL, or a crash): nobody
// will commit them, so the next run into the same directory removes them.
void RemoveStaleStaging(const std::string& directory) {
    std::error_code ec;
    for (fs::directory_iterator it(directory, ec), end; !ec && it != end; it.increment(ec)) {
        std::string name = it->path().filename().string();
        if (name.rfind(kStagingPrefix, 0) != 0) continue;
        // ".holo-partial-PID" or ".holo-partial-PID-N".
        std::string_view digits = std::string_view(name).substr(kStagingPrefix.size());
        long pid = 0;
        auto [ptr, error] = std::from_chars(digits.data(), digits.data() + digits.size(), pid);
        if (error != std::errc() || (ptr != digits.data() + digits.size() && *ptr != '-') || pid <= 0)
            continue;
        if (pid == long(::getpid()) || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
        std::error_code removeError;
        fs::remove_all(it->path(), removeError);
    }
}

}  // namespace

StagedDirectory::StagedDirectory(std::string directory, bool create) : directory_(std::move(directory)) {
    std::error_code ec;
    if (directory_.empty()) directory_ = ".";
    if (create) {
        // Remember the folders that do not exist yet, so that a failed run removes them again.
        for (fs::path p = fs::path(directory_); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
            created_.insert(created_.begin(), p.string());
            if (p == p.parent_path()) break;
        }
        CreateOutputDirectory(directory_);
        for (const std::string& dir : created_) RegisterPartial(dir, PartialKind::Created);
    } else if (!fs::is_directory(directory_, ec)) {
        ThrowInput("{}: no such directory", directory_);
    }
    RemoveStaleStaging(directory_);
    // One folder per object: two staged outputs of one process into one directory stay apart.
    static std::atomic<int> counter{0};
    int index = counter++;
    staging_ =
        (fs::path(directory_) / (index == 0 ? fmt::format("{}{}", kStagingPrefix, ::getpid())
                                            : fmt::format("{}{}-{}", kStagingPrefix, ::getpid(), index)))
            .string();
    fs::remove_all(staging_, ec);
    if (!fs::create_directory(staging_, ec) || ec) {
        std::string reason = ec ? ec.message() : "exists";
        for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
            fs::remove(*it, ec);
            UnregisterPartial(*it);
        }
        ThrowInput("{}: cannot create a staging folder: {}", directory_, reason);
    }
    RegisterPartial(staging_, PartialKind::Staging);
}

StagedDirectory::~StagedDirectory() {
    std::error_code ec;
    fs::remove_all(staging_, ec);
    UnregisterPartial(staging_);
    // Innermost first; fs::remove leaves a folder that something else has written into.
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
        if (!committed_) fs::remove(*it, ec);
        UnregisterPartial(*it);
    }
}

std::string StagedDirectory::File(const std::string& name) {
    names_.push_back(name);
    // Not registered one by one (a long render stages thousands): the signal handler empties
    // the whole staging folder.
    return (fs::path(staging_) / name).string();
}

void StagedDirectory::Commit() {
    HOLO_CHECK(!committed_);
    for (const std::string& name : names_) {
        fs::path from = fs::path(staging_) / name;
        if (!fs::exists(from)) continue;
        std::error_code ec;
        fs::rename(from, fs::path(directory_) / name, ec);
        if (ec) ThrowInput("{}: cannot move {} into place: {}", directory_, name, ec.message());
    }
    committed_ = true;
}

}  // namespace holo
