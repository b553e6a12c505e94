#include "holo/gpu/vulkan_disk_cache.h"

#include <fmt/format.h>

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <system_error>

#include "holo/io/file.h"
#include "holo/propagate/fft.h"
#include "holo/propagate/transfer_cache.h"
#include "holo/util/cache_folder.h"
#include "holo/util/error.h"

namespace holo {

namespace {

constexpr char kMagic[8] = {'H', 'O', 'L', 'O', '-', 'V', 'C', '1'};

struct Header {
    char magic[8];
    uint64_t keyLength;
    uint64_t payloadBytes;
    uint64_t checksum;
};

std::size_t Padded(std::size_t bytes) { return (bytes + 7) / 8 * 8; }

// A file of at most this size is read whole: VkFFT's kernels and a pipeline cache are a few MiB.
constexpr std::size_t kMaxFileBytes = std::size_t(1) << 30;

}  // namespace

std::string VulkanCacheFolder(const std::string& cacheDir) {
    if (const char* off = std::getenv("HOLO_VULKAN_NO_DISK_CACHE"); off && *off && std::strcmp(off, "0") != 0)
        return {};
    const std::string root = ResolveCacheDirectory(cacheDir);
    if (root.empty()) return {};
    return (std::filesystem::path(root) / "vulkan").string();
}

std::size_t EnvironmentNumber(const char* name, std::size_t fallback, std::size_t low, std::size_t high,
                              const char* expected, const std::string& hint) {
    const char* value = std::getenv(name);
    if (!value || !*value) return fallback;
    // Digits only: from_chars takes no sign, space or suffix, and reports a value too large.
    const char* end = value + std::strlen(value);
    std::size_t number = 0;
    const std::from_chars_result parsed = std::from_chars(value, end, number);
    if (parsed.ec != std::errc() || parsed.ptr != end || number < low || number > high)
        ThrowInput("{} = \"{}\": expected {}, {}", name, value, expected, hint);
    return number;
}

std::size_t EnvironmentBytes(const char* name, std::size_t fallback, const std::string& hint) {
    return EnvironmentNumber(name, fallback, 0, SIZE_MAX, "a byte count", hint);
}

std::size_t VulkanCacheBudget() {
    return EnvironmentBytes("HOLO_VULKAN_CACHE_BYTES", kDefaultVulkanCacheBytes,
                            fmt::format("a non-negative integer (0 keeps only the file just written; unset: {} MiB)",
                                        kDefaultVulkanCacheBytes >> 20));
}

std::string DeviceCacheTag(const VkPhysicalDeviceProperties& properties) {
    std::string uuid;
    for (uint8_t byte : properties.pipelineCacheUUID) uuid += fmt::format("{:02x}", byte);
    return fmt::format("{:04x}-{:04x}-{:08x}-{}", properties.vendorID, properties.deviceID, properties.driverVersion,
                       uuid);
}

std::string VulkanCachePath(const std::string& folder, const std::string& stem, const std::string& key) {
    if (folder.empty()) return {};
    std::vector<char> text(key.begin(), key.end());
    text.resize(Padded(text.size()), '\0');
    const uint64_t hash = TransferChecksum(text.data(), text.size()) ^ key.size();
    return (std::filesystem::path(folder) / fmt::format("{}-{:016x}.hvc", stem, hash)).string();
}

bool ReadVulkanCacheFile(const std::string& path, const std::string& key, std::vector<uint8_t>& payload) {
    payload.clear();
    if (path.empty()) return false;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false;
    std::vector<uint8_t> file;
    try {
        file = ReadFileBytes(path, kMaxFileBytes);
    } catch (const std::exception&) {
        return false;  // unreadable or too large: as if absent
    }
    Header header;
    if (file.size() < sizeof(header)) return false;
    std::memcpy(&header, file.data(), sizeof(header));
    if (std::memcmp(header.magic, kMagic, 8) != 0 || header.keyLength != key.size() ||
        header.payloadBytes > kMaxFileBytes)
        return false;
    const std::size_t payloadOffset = sizeof(header) + Padded(key.size());
    if (file.size() != payloadOffset + Padded(header.payloadBytes) ||
        std::memcmp(file.data() + sizeof(header), key.data(), key.size()) != 0)
        return false;
    if (TransferChecksum(file.data() + payloadOffset, Padded(header.payloadBytes)) != header.checksum) return false;
    payload.assign(file.begin() + std::ptrdiff_t(payloadOffset),
                   file.begin() + std::ptrdiff_t(payloadOffset + header.payloadBytes));
    MarkCacheFileUsed(path);
    return true;
}

bool WriteVulkanCacheFile(const std::string& path, const std::string& key, const void* payload, std::size_t bytes,
                          std::size_t budgetBytes) {
    if (path.empty()) return false;
    const std::size_t payloadOffset = sizeof(Header) + Padded(key.size());
    std::vector<uint8_t> file(payloadOffset + Padded(bytes), 0);
    std::memcpy(file.data() + sizeof(Header), key.data(), key.size());
    if (bytes > 0) std::memcpy(file.data() + payloadOffset, payload, bytes);
    Header header;
    std::memcpy(header.magic, kMagic, 8);
    header.keyLength = key.size();
    header.payloadBytes = bytes;
    header.checksum = TransferChecksum(file.data() + payloadOffset, Padded(bytes));
    std::memcpy(file.data(), &header, sizeof(header));
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    try {
        WriteFileAtomically(path, [&](AtomicFile& out) { out.Write(file.data(), file.size()); });
    } catch (const std::exception&) {
        return false;  // the temporary file is gone; an earlier file stays as it was
    }
    TrimCacheFolder(std::filesystem::path(path).parent_path(), ".hvc", budgetBytes, path);
    return true;
}

std::size_t VulkanMaxBufferBytes() {
    return EnvironmentNumber("HOLO_VULKAN_MAX_BUFFER_BYTES", SIZE_MAX, 1, SIZE_MAX, "a byte count",
                             "a positive integer (unset: the device's limit)");
}

}  // namespace holo
