#include "holo/io/cleanup.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <time.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace holo {
namespace {

// A slot's state: free, being written by a registering thread, or holding a path.
enum SlotState : int { kFree = 0, kBusy = 1, kLive = 2 };

struct Slot {
    std::atomic<int> state{kFree};
    int kind = 0;  // PartialKind
    char path[4096]{};
};

// Zero-initialised storage, constant-initialised (constinit: no start-up code, which wrote
// every slot's state and touched all 2 MB of pages at every process start): untouched pages
// cost no memory. Plain loads and stores of the atomics are lock-free, which the signal
// handler needs.
constinit std::array<Slot, 512> gSlots{};
std::atomic<uint64_t> gOrder{0};
std::array<uint64_t, 512> gSlotOrder{};

// Empties a staging folder with raw system calls only (openat, getdents64, unlinkat): a signal
// handler may not use opendir or std::filesystem. Subfolders (eval's tables/, images/) are
// emptied and removed too, up to a depth of 8; each level reads into its own stack buffer.
void EmptyFolderAt(int parent, const char* path, int depth) noexcept {
    int fd = ::openat(parent, path, O_RDONLY | O_DIRECTORY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) return;
    alignas(8) char buffer[4096];
    for (int pass = 0; pass < 1000000; ++pass) {
        long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
        if (n <= 0) break;
        for (long offset = 0; offset < n;) {
            // struct linux_dirent64: ino (8), off (8), reclen (2), type (1), name.
            unsigned short length;
            std::memcpy(&length, buffer + offset + 16, sizeof length);
            const unsigned char type = static_cast<unsigned char>(buffer[offset + 18]);
            const char* name = buffer + offset + 19;
            if (!(name[0] == '.' && (name[1] == 0 || (name[1] == '.' && name[2] == 0)))) {
                if (type == DT_DIR) {
                    if (depth < 8) EmptyFolderAt(fd, name, depth + 1);
                    ::unlinkat(fd, name, AT_REMOVEDIR);
                } else {
                    ::unlinkat(fd, name, 0);
                }
            }
            offset += length;
        }
    }
    ::close(fd);
}

void EmptyFolder(const char* path) noexcept { EmptyFolderAt(AT_FDCWD, path, 0); }

void RemoveAll() noexcept {
    for (Slot& slot : gSlots)
        if (slot.state.load(std::memory_order_acquire) == kLive && slot.kind == int(PartialKind::File))
            ::unlink(slot.path);
    // Folders: the last registered (the innermost) first.
    for (;;) {
        int best = -1;
        for (std::size_t i = 0; i < gSlots.size(); ++i)
            if (gSlots[i].state.load(std::memory_order_acquire) == kLive &&
                gSlots[i].kind != int(PartialKind::File) &&
                (best < 0 || gSlotOrder[i] > gSlotOrder[std::size_t(best)]))
                best = int(i);
        if (best < 0) break;
        Slot& slot = gSlots[std::size_t(best)];
        // Other threads may still be writing into a staging folder while a signal handler runs
        // here (the writers of one frame's files work in parallel): empty and retry while a
        // file appeared in between, for up to about 50 ms.
        for (int attempt = 0; attempt < 100; ++attempt) {
            if (slot.kind == int(PartialKind::Staging)) EmptyFolder(slot.path);
            if (::rmdir(slot.path) == 0 || errno != ENOTEMPTY) break;
            const timespec pause{0, 500000};
            ::nanosleep(&pause, nullptr);
        }
        slot.state.store(kFree, std::memory_order_release);
    }
}

void OnSignal(int signal) {
    const int savedErrno = errno;
    RemoveAll();
    errno = savedErrno;
    // Die of the signal, as without the handler, so the parent sees it.
    ::signal(signal, SIG_DFL);
    ::raise(signal);
}

}  // namespace

void RegisterPartial(const std::string& path, PartialKind kind) {
    if (path.empty() || path.size() >= sizeof(Slot::path)) return;
    for (std::size_t i = 0; i < gSlots.size(); ++i) {
        int expected = kFree;
        if (!gSlots[i].state.compare_exchange_strong(expected, kBusy, std::memory_order_acq_rel)) continue;
        std::memcpy(gSlots[i].path, path.c_str(), path.size() + 1);
        gSlots[i].kind = int(kind);
        gSlotOrder[i] = gOrder.fetch_add(1);
        gSlots[i].state.store(kLive, std::memory_order_release);
        return;
    }
}

void UnregisterPartial(const std::string& path) {
    for (Slot& slot : gSlots) {
        if (slot.state.load(std::memory_order_acquire) != kLive || path != slot.path) continue;
        int expected = kLive;
        if (slot.state.compare_exchange_strong(expected, kBusy, std::memory_order_acq_rel)) {
            slot.state.store(kFree, std::memory_order_release);
            return;
        }
    }
}

void InstallPartialCleanupOnSignals() {
    struct sigaction action {};
    action.sa_handler = OnSignal;
    sigemptyset(&action.sa_mask);
    for (int signal : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal, &action, nullptr);
}

void RemoveRegisteredPartials() noexcept { RemoveAll(); }

std::string UserPath(const std::string& path) {
    namespace fs = std::filesystem;
    fs::path p(path);
    fs::path parent = p.parent_path();
    if (parent.filename().string().rfind(".holo-partial-", 0) != 0) return path;
    std::string name = p.filename().string();
    // An AtomicFile temporary: ".NAME.tmp-<unique>".
    if (std::size_t tmp = name.rfind(".tmp-"); name.size() > 1 && name[0] == '.' && tmp != std::string::npos)
        name = name.substr(1, tmp - 1);
    return (parent.parent_path() / name).string();
}

}  // namespace holo
