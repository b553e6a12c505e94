// Transfer functions kept on disk beside the FFTW wisdom, so that a new process does not build
// again what an earlier one built (docs/propagation.md "Caching and threads"). One file per
// transfer function, <cache>/transfer/<hash of the key>.htf:
//   "HOLO-TF2", the key's length, the value count, a checksum of the values (64-bit words),
//   the key's text, zeros up to a multiple of 64 bytes, the values (complex float, the FFT
//   grid's layout). A file is mapped, not read: no copy, and its values are 64-byte aligned.
// The key is the text of everything the bytes depend on (TransferKey); a file whose key,
// size or checksum does not match is ignored (and replaced on the next save). Files are
// written to a temporary name and renamed, so readers see a whole file or none.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "holo/util/aligned.h"

namespace holo {

// 64-bit checksum of `bytes` bytes (a multiple of 8): four interleaved multiply-xor chains.
uint64_t TransferChecksum(const void* data, std::size_t bytes);

// The file of `key` under `cacheDir` ("" when cacheDir is empty).
std::string TransferCachePath(const std::string& cacheDir, const std::string& key);

// A valid transfer file mapped read-only; its values stay valid (and unchanged, whatever
// happens to the file) while the object lives.
class MappedTransfer {
  public:
    ~MappedTransfer();
    MappedTransfer(const MappedTransfer&) = delete;
    MappedTransfer& operator=(const MappedTransfer&) = delete;
    const Complex* Values() const { return values_; }

  private:
    friend std::unique_ptr<MappedTransfer> MapTransferFile(const std::string&, const std::string&, std::size_t);
    MappedTransfer() = default;
    void* base_ = nullptr;
    std::size_t length_ = 0;
    const Complex* values_ = nullptr;
};

// The file at `path` if it holds `count` values for `key` and its checksum matches; null if not.
std::unique_ptr<MappedTransfer> MapTransferFile(const std::string& path, const std::string& key, std::size_t count);

// Writes the file; false (and nothing left behind) when it cannot. Then removes the least
// recently used transfer files beyond `budgetBytes` in that folder, never this one
// (util/cache_folder.h; a load counts as a use).
bool SaveTransferFile(const std::string& path, const std::string& key, const Complex* values, std::size_t count,
                      std::size_t budgetBytes);

}  // namespace holo
