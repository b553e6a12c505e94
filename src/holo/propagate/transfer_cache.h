// Transfer functions kept on disk beside the FFTW wisdom, so that a new process does not build
// again what an earlier one built (docs/propagation.md "Caching and threads"). One file per
// transfer function, <cache>/transfer/<hash of the key>.htf:
//   "HOLO-TF1", the key's length and text, the value count, the values (complex float, the
//   FFT grid's layout), a checksum of the values.
// The key is the text of everything the bytes depend on (TransferKey); a file whose key,
// size or checksum does not match is ignored (and replaced on the next save). Files are
// written to a temporary name and renamed, so readers see a whole file or none.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "holo/util/aligned.h"

namespace holo {

// 64-bit checksum of `bytes` bytes (a multiple of 8): four interleaved multiply-xor chains.
uint64_t TransferChecksum(const void* data, std::size_t bytes);

// The file of `key` under `cacheDir` ("" when cacheDir is empty).
std::string TransferCachePath(const std::string& cacheDir, const std::string& key);

// Reads `count` values into `values` if `path` holds a valid file for `key`.
bool LoadTransferFile(const std::string& path, const std::string& key, Complex* values, std::size_t count);

// Writes the file; false (and nothing left behind) when it cannot. Then removes the least
// recently used transfer files beyond `budgetBytes` in that folder.
bool SaveTransferFile(const std::string& path, const std::string& key, const Complex* values, std::size_t count,
                      std::size_t budgetBytes);

}  // namespace holo
