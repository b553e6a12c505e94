// What the Vulkan backend keeps on disk between processes (docs/gpu.md "Caches on disk"): the
// driver's pipeline cache and VkFFT's compiled kernels, in <holo cache>/vulkan/ (the folder of
// ResolveCacheDirectory: propagate.cache_dir, else $HOLO_CACHE_DIR, else $HOME/.cache/holo).
// HOLO_VULKAN_NO_DISK_CACHE=1 switches both off. One file per blob:
//   "HOLO-VC1", the key's length, the payload's length, a checksum of the payload (zero-padded
//   to 8 bytes), the key's text, zeros to 8 bytes, the payload, zeros to 8 bytes.
// The key is the text of everything the payload depends on, the device's identity included
// (DeviceCacheTag); a file whose key, size or checksum does not match reads as absent (and is
// replaced on the next save). Writes go to a temporary file renamed over the destination.
// After each write the folder's least recently used .hvc files beyond a byte budget are
// removed (util/cache_folder.h); a successful read counts as a use.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace holo {

// <ResolveCacheDirectory(cacheDir)>/vulkan for a run's propagate.cache_dir (`cacheDir`, "" for
// the default root), or "" when there is no cache folder or HOLO_VULKAN_NO_DISK_CACHE=1.
std::string VulkanCacheFolder(const std::string& cacheDir);

// The folder's byte budget when HOLO_VULKAN_CACHE_BYTES is unset: some 650 VkFFT plans' kernels
// at 320 x 180 (about 400 KiB each), fewer of bigger grids'.
inline constexpr std::size_t kDefaultVulkanCacheBytes = std::size_t(256) << 20;

// The folder's byte budget: $HOLO_VULKAN_CACHE_BYTES (a non-negative integer; 0 keeps only the
// file just written), kDefaultVulkanCacheBytes when unset or empty. Anything else throws
// InputError naming the variable. Read with the folder when the context is made, and by
// MakeDeviceRays before it (there a failed context means "trace on the CPU").
std::size_t VulkanCacheBudget();

// The whole number the environment variable `name` holds, `fallback` when unset or empty;
// digits only (no sign, space or suffix) from `low` to `high`, else one line naming the
// variable, "expected <expected>, <hint>", exit 2.
std::size_t EnvironmentNumber(const char* name, std::size_t fallback, std::size_t low, std::size_t high,
                              const char* expected, const std::string& hint);
// EnvironmentNumber of a byte count, any size.
std::size_t EnvironmentBytes(const char* name, std::size_t fallback, const std::string& hint);

// HOLO_VULKAN_MAX_BUFFER_BYTES (docs/gpu.md): the most bytes one buffer may span, below the
// device's own limit, to rehearse a smaller device; SIZE_MAX when unset; 0 is refused.
std::size_t VulkanMaxBufferBytes();

// The device and driver a compiled blob belongs to: vendor, device, driver version and the
// pipeline-cache UUID, as text usable in a file name.
std::string DeviceCacheTag(const VkPhysicalDeviceProperties& properties);

// The file for `key` in `folder`: <folder>/<stem>-<hash of key>.hvc ("" when folder is "").
std::string VulkanCachePath(const std::string& folder, const std::string& stem, const std::string& key);

// The payload stored for `key` at `path`; false (and `payload` empty) when the file is
// missing, damaged or for another key.
bool ReadVulkanCacheFile(const std::string& path, const std::string& key, std::vector<uint8_t>& payload);

// Writes the file; false (and nothing left behind) when it cannot. Then removes the least
// recently used .hvc files of its folder beyond `budgetBytes`, never this one.
bool WriteVulkanCacheFile(const std::string& path, const std::string& key, const void* payload, std::size_t bytes,
                          std::size_t budgetBytes);

}  // namespace holo
