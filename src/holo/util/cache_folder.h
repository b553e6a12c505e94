// The byte budget of a cache folder on disk, shared by the transfer files
// (propagate/transfer_cache.h, <cache>/transfer/*.htf) and the Vulkan backend's files
// (gpu/vulkan_disk_cache.h, <cache>/vulkan/*.hvc). Recency is a file's modification time: a
// save sets it and a successful load refreshes it (MarkCacheFileUsed), because access times
// are often not kept (noatime, relatime). Other processes may read, write and trim the same
// folder at once; whatever they do, these functions never throw and never fail a run.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace holo {

// Removes the least recently used files of `folder` whose names end in `extension` (".hvc")
// until those left fit in `budgetBytes`. `keep` (the file just written, in `folder`) counts
// towards the total but is never removed, so a budget of 0 leaves it alone. Other files, and
// files that vanish or cannot be removed meanwhile, are left as they are.
void TrimCacheFolder(const std::filesystem::path& folder, const std::string& extension,
                     std::size_t budgetBytes, const std::filesystem::path& keep);

// Sets the file's modification time to now: it was just used, so it is trimmed last.
void MarkCacheFileUsed(const std::filesystem::path& path);

}  // namespace holo
