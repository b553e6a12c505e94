#include "holo/util/cache_folder.h"

#include <algorithm>
#include <cstdint>
#include <system_error>
#include <vector>

namespace holo {

namespace {

struct CacheFile {
    std::filesystem::path path;
    std::filesystem::file_time_type time;
    std::uintmax_t size;
};

// The files of `folder` ending in `extension`, oldest first (by name where the times tie, so
// that the order does not depend on the directory's). A file whose size or time cannot be read
// (removed meanwhile) is left out.
std::vector<CacheFile> FilesByAge(const std::filesystem::path& folder, const std::string& extension) {
    namespace fs = std::filesystem;
    std::vector<CacheFile> files;
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        if (it->path().extension() != extension) continue;
        std::error_code typeError, sizeError, timeError;
        if (!it->is_regular_file(typeError)) continue;
        const std::uintmax_t size = it->file_size(sizeError);
        const fs::file_time_type time = it->last_write_time(timeError);
        if (typeError || sizeError || timeError) continue;
        files.push_back({it->path(), time, size});
    }
    std::sort(files.begin(), files.end(), [](const CacheFile& a, const CacheFile& b) {
        return a.time != b.time ? a.time < b.time : a.path < b.path;
    });
    return files;
}

}  // namespace

void TrimCacheFolder(const std::filesystem::path& folder, const std::string& extension,
                     std::size_t budgetBytes, const std::filesystem::path& keep) {
    const std::vector<CacheFile> files = FilesByAge(folder, extension);
    std::uintmax_t total = 0;
    for (const CacheFile& file : files) total += file.size;
    for (const CacheFile& file : files) {
        if (total <= budgetBytes) break;
        if (file.path.filename() == keep.filename()) continue;
        std::error_code ec;
        std::filesystem::remove(file.path, ec);
        if (!ec) total -= file.size;  // removed, or gone already (another process trimmed it)
    }
}

void MarkCacheFileUsed(const std::filesystem::path& path) {
    std::error_code ec;  // a read-only folder: the file keeps its age
    std::filesystem::last_write_time(path, std::filesystem::file_time_type::clock::now(), ec);
}

}  // namespace holo
