#include "holo/batch/sha256.h"

#include <atomic>
#include <bit>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "holo/util/error.h"

#if defined(__x86_64__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace holo {

namespace {

// FIPS 180-4 section 4.2.2: the first 32 bits of the fractional parts of the cube roots of the
// first 64 primes.
constexpr std::array<uint32_t, 64> kRound = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

uint32_t LoadBigEndian(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}


// Section 6.2.2: one 512-bit block, portable.
void PortableBlock(std::array<uint32_t, 8>& state, const uint8_t* block) {
    std::array<uint32_t, 64> w;
    for (int t = 0; t < 16; ++t) w[t] = LoadBigEndian(block + 4 * t);
    for (int t = 16; t < 64; ++t) {
        const uint32_t s0 = std::rotr(w[t - 15], 7) ^ std::rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
        const uint32_t s1 = std::rotr(w[t - 2], 17) ^ std::rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
        w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    uint32_t a = state[0], b = state[1], c = state[2], d = state[3];
    uint32_t e = state[4], f = state[5], g = state[6], h = state[7];
    for (int t = 0; t < 64; ++t) {
        const uint32_t sum1 = std::rotr(e, 6) ^ std::rotr(e, 11) ^ std::rotr(e, 25);
        const uint32_t choose = (e & f) ^ (~e & g);
        const uint32_t t1 = h + sum1 + choose + kRound[t] + w[t];
        const uint32_t sum0 = std::rotr(a, 2) ^ std::rotr(a, 13) ^ std::rotr(a, 22);
        const uint32_t majority = (a & b) ^ (a & c) ^ (b & c);
        const uint32_t t2 = sum0 + majority;
        h = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
    }
    state[0] += a, state[1] += b, state[2] += c, state[3] += d;
    state[4] += e, state[5] += f, state[6] += g, state[7] += h;
}

}  // namespace

// Section 5.3.3: the initial hash value.
Sha256::Sha256()
    : state_{0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19} {}

namespace {

#if defined(__x86_64__)
// The same with the SHA extensions: the state kept as (A, B, E, F) and (C, D, G, H), two
// rounds per sha256rnds2, the message schedule by sha256msg1 / sha256msg2.
__attribute__((target("sha,sse4.1,ssse3"))) void HardwareBlocks(std::array<uint32_t, 8>& state, const uint8_t* data,
                                                                  std::size_t count) {
    const __m128i byteSwap = _mm_set_epi64x(0x0c0d0e0f08090a0bll, 0x0405060700010203ll);
    __m128i dcba = _mm_loadu_si128(reinterpret_cast<const __m128i*>(state.data()));
    __m128i hgfe = _mm_loadu_si128(reinterpret_cast<const __m128i*>(state.data() + 4));
    const __m128i cdab = _mm_shuffle_epi32(dcba, 0xB1);
    const __m128i efgh = _mm_shuffle_epi32(hgfe, 0x1B);
    __m128i abef = _mm_alignr_epi8(cdab, efgh, 8);
    __m128i cdgh = _mm_blend_epi16(efgh, cdab, 0xF0);
    for (std::size_t b = 0; b < count; ++b, data += 64) {
        const __m128i abefStart = abef, cdghStart = cdgh;
        __m128i w[4];  // the last four groups of four schedule words
        for (int group = 0; group < 16; ++group) {
            __m128i& words = w[group & 3];
            if (group < 4) {
                words = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 16 * group)), byteSwap);
            } else {
                // W[t] = s1(W[t-2]) + W[t-7] + s0(W[t-15]) + W[t-16], four at a time.
                const __m128i& last = w[(group - 1) & 3];
                const __m128i& before = w[(group - 2) & 3];
                __m128i partial = _mm_sha256msg1_epu32(words, w[(group - 3) & 3]);
                partial = _mm_add_epi32(partial, _mm_alignr_epi8(last, before, 4));
                words = _mm_sha256msg2_epu32(partial, last);
            }
            __m128i message =
                _mm_add_epi32(words, _mm_loadu_si128(reinterpret_cast<const __m128i*>(kRound.data() + 4 * group)));
            cdgh = _mm_sha256rnds2_epu32(cdgh, abef, message);
            message = _mm_shuffle_epi32(message, 0x0E);
            abef = _mm_sha256rnds2_epu32(abef, cdgh, message);
        }
        abef = _mm_add_epi32(abef, abefStart);
        cdgh = _mm_add_epi32(cdgh, cdghStart);
    }
    const __m128i feba = _mm_shuffle_epi32(abef, 0x1B);
    const __m128i dchg = _mm_shuffle_epi32(cdgh, 0xB1);
    dcba = _mm_blend_epi16(feba, dchg, 0xF0);
    hgfe = _mm_alignr_epi8(dchg, feba, 8);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(state.data()), dcba);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(state.data() + 4), hgfe);
}

bool CpuHasSha() {
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
    const bool sha = (ebx >> 29) & 1u;
    if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return false;
    const bool sse41 = (ecx >> 19) & 1u, ssse3 = (ecx >> 9) & 1u;
    return sha && sse41 && ssse3;
}
#else
bool CpuHasSha() { return false; }
#endif

std::atomic<bool>& HardwareSwitch() {
    static std::atomic<bool> use(CpuHasSha());
    return use;
}

}  // namespace

bool Sha256HardwareAvailable() { return CpuHasSha(); }
void UseSha256Hardware(bool use) { HardwareSwitch() = use && CpuHasSha(); }

void Sha256::Blocks(const uint8_t* data, std::size_t count) {
#if defined(__x86_64__)
    if (HardwareSwitch()) {
        HardwareBlocks(state_, data, count);
        return;
    }
#endif
    for (std::size_t b = 0; b < count; ++b) PortableBlock(state_, data + 64 * b);
}

void Sha256::Update(std::span<const uint8_t> bytes) {
    totalBytes_ += bytes.size();
    std::size_t at = 0;
    if (buffered_ > 0) {
        const std::size_t take = std::min(bytes.size(), 64 - buffered_);
        std::memcpy(buffer_.data() + buffered_, bytes.data(), take);
        buffered_ += take, at = take;
        if (buffered_ < 64) return;
        Blocks(buffer_.data(), 1);
        buffered_ = 0;
    }
    const std::size_t whole = (bytes.size() - at) / 64;
    Blocks(bytes.data() + at, whole);
    at += 64 * whole;
    std::memcpy(buffer_.data(), bytes.data() + at, bytes.size() - at);
    buffered_ = bytes.size() - at;
}

// Section 5.1.1: a 1 bit, zeros, and the message length in bits as 64-bit big endian.
std::array<uint8_t, 32> Sha256::Finish() {
    const uint64_t bits = totalBytes_ * 8;
    std::array<uint8_t, 72> pad{};
    pad[0] = 0x80;
    const std::size_t zeros = (buffered_ < 56 ? 56 - buffered_ : 120 - buffered_);
    for (int i = 0; i < 8; ++i) pad[zeros + std::size_t(i)] = uint8_t(bits >> (56 - 8 * i));
    Update({pad.data(), zeros + 8});
    std::array<uint8_t, 32> digest;
    for (int i = 0; i < 8; ++i)
        for (int k = 0; k < 4; ++k) digest[std::size_t(4 * i + k)] = uint8_t(state_[std::size_t(i)] >> (24 - 8 * k));
    return digest;
}

namespace {
std::string Hex(const std::array<uint8_t, 32>& digest) {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string text;
    for (uint8_t byte : digest) text += kDigits[byte >> 4], text += kDigits[byte & 15];
    return text;
}
}  // namespace

std::string Sha256Hex(std::span<const uint8_t> bytes) {
    Sha256 sha;
    sha.Update(bytes);
    return Hex(sha.Finish());
}

std::string Sha256File(const std::string& path) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!file) ThrowInput("{}: cannot read ({})", path, std::strerror(errno));
    Sha256 sha;
    std::vector<uint8_t> chunk(std::size_t(1) << 20);
    while (std::size_t n = std::fread(chunk.data(), 1, chunk.size(), file.get())) sha.Update({chunk.data(), n});
    if (std::ferror(file.get())) ThrowInput("{}: read error", path);
    return Hex(sha.Finish());
}

}  // namespace holo
