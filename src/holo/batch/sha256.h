// SHA-256 (FIPS 180-4) for the batch manifest: every output file is listed with its digest, so
// that a resumed run can tell a complete item from a damaged one and two runs can be compared
// file by file. Small and self-contained; the build links no crypto library.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace holo {

class Sha256 {
  public:
    Sha256();
    void Update(std::span<const uint8_t> bytes);
    void Update(const void* data, std::size_t size) { Update({static_cast<const uint8_t*>(data), size}); }
    // The digest; the object is spent afterwards.
    std::array<uint8_t, 32> Finish();

  private:
    void Blocks(const uint8_t* data, std::size_t count);

    std::array<uint32_t, 8> state_;
    std::array<uint8_t, 64> buffer_{};
    std::size_t buffered_ = 0;
    uint64_t totalBytes_ = 0;
};

// The x86 SHA extensions are used when the CPU has them (about 5x the portable code); tests
// switch them off to compare the two paths. Returns whether they are available.
bool Sha256HardwareAvailable();
void UseSha256Hardware(bool use);

// Lower-case hexadecimal digest of `bytes`.
std::string Sha256Hex(std::span<const uint8_t> bytes);
// Of a file's whole content; throws InputError naming the file when it cannot be read.
std::string Sha256File(const std::string& path);

}  // namespace holo
