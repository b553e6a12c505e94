#include "holo/io/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include "holo/io/cleanup.h"
#include "holo/util/error.h"

namespace holo {
namespace {

std::string Reason(int error) { return std::strerror(error); }

// What a pipe or socket may deliver (its size is unknown up front): 256 MiB.
constexpr std::size_t kMaxStreamBytes = std::size_t(1) << 28;

// A name no other writer (thread or process) picks: pid, a process-wide counter and a
// random word; O_EXCL catches the rest.
std::string TempName(const std::filesystem::path& target) {
    static std::atomic<uint64_t> counter{0};
    thread_local std::mt19937_64 random{std::random_device{}()};
    return fmt::format(".{}.tmp-{}-{}-{:08x}", target.filename().string(), ::getpid(), counter++,
                       uint32_t(random()));
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
    namespace fs = std::filesystem;
    fs::path target(path_);
    if (target.filename().empty()) ThrowInput("{}: not a file name", UserPath(path_));
    std::error_code ec;
    if (fs::is_directory(target, ec)) ThrowInput("{}: cannot write file: is a directory", UserPath(path_));
    fs::path dir = target.parent_path();
    for (int attempt = 0; attempt < 100; ++attempt) {
        fs::path temp = dir / TempName(target);
        int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd < 0) {
            if (errno == EEXIST) continue;
            ThrowInput("{}: cannot create file ({})", UserPath(path_), Reason(errno));
        }
        stream_ = ::fdopen(fd, "wb");
        if (!stream_) {
            int error = errno;
            ::close(fd);
            ::unlink(temp.c_str());
            ThrowInput("{}: cannot create file ({})", UserPath(path_), Reason(error));
        }
        tempPath_ = temp.string();
        RegisterPartial(tempPath_, PartialKind::File);
        return;
    }
    ThrowInput("{}: cannot create a temporary file beside it", UserPath(path_));
}

AtomicFile::~AtomicFile() {
    if (!committed_) Discard();
}

void AtomicFile::Discard() noexcept {
    if (stream_) std::fclose(stream_);
    stream_ = nullptr;
    if (!tempPath_.empty()) {
        ::unlink(tempPath_.c_str());
        UnregisterPartial(tempPath_);
    }
    tempPath_.clear();
}

void AtomicFile::Write(const void* data, std::size_t size) {
    HOLO_CHECK(stream_ != nullptr);
    if (size == 0) return;
    if (std::fwrite(data, 1, size, stream_) != size) {
        int error = errno;
        Discard();
        ThrowInput("{}: write failed ({})", UserPath(path_), Reason(error));
    }
}

void AtomicFile::Commit() {
    HOLO_CHECK(stream_ != nullptr && !committed_);
    bool failed = std::fflush(stream_) != 0 || std::ferror(stream_);
    int error = errno;
    if (std::fclose(stream_) != 0 && !failed) failed = true, error = errno;
    stream_ = nullptr;
    if (failed) {
        Discard();
        ThrowInput("{}: write failed ({})", UserPath(path_), Reason(error));
    }
    if (std::rename(tempPath_.c_str(), path_.c_str()) != 0) {
        error = errno;
        Discard();
        ThrowInput("{}: cannot rename the temporary file into place ({})", UserPath(path_), Reason(error));
    }
    committed_ = true;
    UnregisterPartial(tempPath_);
    tempPath_.clear();
}

void WriteFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& writer) {
    AtomicFile file(path);
    writer(file);
    file.Commit();
}

void CreateOutputDirectory(const std::string& directory) {
    namespace fs = std::filesystem;
    if (directory.empty()) return;
    std::error_code ec;
    fs::create_directories(directory, ec);
    if (ec) ThrowInput("{}: cannot create directory ({})", directory, ec.message());
    if (!fs::is_directory(directory, ec)) ThrowInput("{}: exists and is not a directory", directory);
}

std::string Printable(std::string_view text, std::size_t maxLength) {
    std::string out;
    for (char c : text.substr(0, maxLength)) out.push_back(c >= 0x20 && c < 0x7f ? c : '?');
    if (text.size() > maxLength) out += "...";
    return out;
}

std::vector<uint8_t> ReadFileBytes(const std::string& path, std::size_t maxBytes) {
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) ThrowInput("{}: no such file", path);
        ThrowInput("{}: cannot open ({})", path, Reason(errno));
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat info {};
    if (::fstat(fd, &info) != 0) ThrowInput("{}: cannot read ({})", path, Reason(errno));
    if (S_ISDIR(info.st_mode)) ThrowInput("{}: is a directory", path);
    // A device has no end to bound the read by (/dev/zero, /dev/urandom); a pipe may be
    // legitimate (process substitution) but is capped well below the regular-file limit.
    if (S_ISCHR(info.st_mode) || S_ISBLK(info.st_mode)) ThrowInput("{}: is a device, not a file", path);
    if (!S_ISREG(info.st_mode)) maxBytes = std::min(maxBytes, kMaxStreamBytes);
    if (S_ISREG(info.st_mode) && uint64_t(info.st_size) > maxBytes)
        ThrowInput("{}: file too large ({} bytes, at most {})", path, uint64_t(info.st_size), maxBytes);
    std::vector<uint8_t> bytes;
    if (S_ISREG(info.st_mode)) bytes.reserve(std::size_t(info.st_size));
    uint8_t buffer[1 << 16];
    for (;;) {
        ssize_t n = ::read(fd, buffer, sizeof buffer);
        if (n < 0) {
            if (errno == EINTR) continue;
            ThrowInput("{}: cannot read ({})", path, Reason(errno));
        }
        if (n == 0) break;
        if (bytes.size() + std::size_t(n) > maxBytes)
            ThrowInput("{}: file too large (more than {} bytes)", path, maxBytes);
        bytes.insert(bytes.end(), buffer, buffer + n);
    }
    return bytes;
}

}  // namespace holo
