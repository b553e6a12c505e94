#include "holo/propagate/transfer_cache.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>

#include "holo/util/cache_folder.h"

namespace holo {

namespace {

constexpr char kMagic[8] = {'H', 'O', 'L', 'O', '-', 'T', 'F', '2'};

// The fixed part of the header; the key's text follows, then zeros up to PayloadOffset.
struct Header {
    char magic[8];
    uint64_t keyLength;
    uint64_t valueCount;
    uint64_t checksum;
};

std::size_t PayloadOffset(std::size_t keyLength) { return (sizeof(Header) + keyLength + 63) / 64 * 64; }

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

bool WriteExactly(std::FILE* f, const void* data, std::size_t bytes) {
    return std::fwrite(data, 1, bytes, f) == bytes;
}

}  // namespace

uint64_t TransferChecksum(const void* data, std::size_t bytes) {
    const auto* bytePtr = static_cast<const unsigned char*>(data);
    const std::size_t words = bytes / 8;
    uint64_t lane[4] = {0x243F6A8885A308D3ull, 0x13198A2E03707344ull, 0xA4093822299F31D0ull, 0x082EFA98EC4E6C89ull};
    constexpr uint64_t kOdd = 0x9E3779B97F4A7C15ull;
    std::size_t i = 0;
    for (; i + 4 <= words; i += 4)
        for (int l = 0; l < 4; ++l) {
            uint64_t w;
            std::memcpy(&w, bytePtr + 8 * (i + l), 8);
            lane[l] = (lane[l] ^ w) * kOdd;
            lane[l] ^= lane[l] >> 29;
        }
    for (; i < words; ++i) {
        uint64_t w;
        std::memcpy(&w, bytePtr + 8 * i, 8);
        lane[0] = ((lane[0] ^ w) * kOdd) ^ (lane[0] >> 31);
    }
    uint64_t h = bytes;
    for (uint64_t l : lane) h = ((h ^ l) * kOdd) ^ (h >> 32);
    return h;
}

std::string TransferCachePath(const std::string& cacheDir, const std::string& key) {
    if (cacheDir.empty()) return {};
    std::vector<char> text(key.begin(), key.end());
    while (text.size() % 8 != 0) text.push_back('\0');
    uint64_t hash = TransferChecksum(text.data(), text.size()) ^ key.size();
    return (std::filesystem::path(cacheDir) / "transfer" / fmt::format("{:016x}.htf", hash)).string();
}

MappedTransfer::~MappedTransfer() {
    if (base_) ::munmap(base_, length_);
}

std::unique_ptr<MappedTransfer> MapTransferFile(const std::string& path, const std::string& key, std::size_t count) {
    if (path.empty()) return nullptr;
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return nullptr;
    struct stat info {};
    const std::size_t offset = PayloadOffset(key.size()), bytes = count * sizeof(Complex);
    void* base = MAP_FAILED;
    if (::fstat(fd, &info) == 0 && std::size_t(info.st_size) == offset + bytes)
        base = ::mmap(nullptr, offset + bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    ::close(fd);  // the mapping keeps the file
    if (base == MAP_FAILED) return nullptr;
    std::unique_ptr<MappedTransfer> mapped(new MappedTransfer());
    mapped->base_ = base;
    mapped->length_ = offset + bytes;
    const auto* bytePtr = static_cast<const char*>(base);
    Header header;
    std::memcpy(&header, bytePtr, sizeof(header));
    if (std::memcmp(header.magic, kMagic, 8) != 0 || header.keyLength != key.size() || header.valueCount != count ||
        std::memcmp(bytePtr + sizeof(Header), key.data(), key.size()) != 0)
        return nullptr;
    mapped->values_ = reinterpret_cast<const Complex*>(bytePtr + offset);
    if (TransferChecksum(mapped->values_, bytes) != header.checksum) return nullptr;
    MarkCacheFileUsed(path);
    return mapped;
}

bool SaveTransferFile(const std::string& path, const std::string& key, const Complex* values, std::size_t count,
                      std::size_t budgetBytes) {
    namespace fs = std::filesystem;
    if (path.empty()) return false;
    std::error_code ec;
    const fs::path folder = fs::path(path).parent_path();
    fs::create_directories(folder, ec);
    static std::atomic<int> counter{0};
    const std::string temp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    const std::size_t bytes = count * sizeof(Complex);
    Header header;
    std::memcpy(header.magic, kMagic, 8);
    header.keyLength = key.size();
    header.valueCount = count;
    header.checksum = TransferChecksum(values, bytes);
    const std::string padding(PayloadOffset(key.size()) - sizeof(Header) - key.size(), '\0');
    bool ok = false;
    {
        File f(std::fopen(temp.c_str(), "wb"));
        ok = f && WriteExactly(f.get(), &header, sizeof(header)) && WriteExactly(f.get(), key.data(), key.size()) &&
             WriteExactly(f.get(), padding.data(), padding.size()) && WriteExactly(f.get(), values, bytes);
        if (f && std::fflush(f.get()) != 0) ok = false;
    }
    if (ok) {
        fs::rename(temp, path, ec);
        ok = !ec;
    }
    if (!ok) {
        fs::remove(temp, ec);
        return false;
    }
    TrimCacheFolder(folder, ".htf", budgetBytes, path);
    return true;
}

}  // namespace holo
