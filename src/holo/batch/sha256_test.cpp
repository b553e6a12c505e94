// SHA-256 against the FIPS 180-2 appendix examples and NIST's long-message vector.
#include "holo/batch/sha256.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "holo/io/test_support.h"

namespace holo {
namespace {

std::string HexOf(const std::string& text) {
    return Sha256Hex({reinterpret_cast<const uint8_t*>(text.data()), text.size()});
}

TEST(Sha256, KnownVectors) {
    EXPECT_EQ(HexOf(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(HexOf("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(HexOf("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(HexOf(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, SplitUpdatesEqualOneUpdate) {
    // Every split point of a message that spans the 55/56/64-byte padding boundaries.
    std::string text;
    for (int i = 0; i < 130; ++i) text += char('a' + i % 26);
    const std::string whole = HexOf(text);
    for (std::size_t split = 0; split <= text.size(); split += 7) {
        Sha256 sha;
        sha.Update(text.data(), split);
        sha.Update(text.data() + split, text.size() - split);
        std::array<uint8_t, 32> digest = sha.Finish();
        std::string hex;
        for (uint8_t b : digest) hex += fmt::format("{:02x}", b);
        EXPECT_EQ(hex, whole) << "split at " << split;
    }
}

TEST(Sha256, HardwareAndPortablePathsAgree) {
    if (!Sha256HardwareAvailable()) GTEST_SKIP() << "this CPU has no SHA extensions: only the portable path runs";
    testing::Lcg lcg(11);
    std::vector<uint8_t> bytes(100003);
    for (uint8_t& b : bytes) b = uint8_t(lcg.Next() >> 56);
    for (std::size_t size : {std::size_t(0), std::size_t(55), std::size_t(64), std::size_t(1000), bytes.size()}) {
        UseSha256Hardware(false);
        const std::string portable = Sha256Hex({bytes.data(), size});
        UseSha256Hardware(true);
        EXPECT_EQ(Sha256Hex({bytes.data(), size}), portable) << size << " bytes";
    }
    UseSha256Hardware(false);
    EXPECT_EQ(HexOf("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    UseSha256Hardware(true);
}

TEST(Sha256, FileMatchesBytes) {
    testing::ScopedTempDir dir;
    testing::WriteText(dir.File("a.txt"), "abc");
    EXPECT_EQ(Sha256File(dir.File("a.txt")), HexOf("abc"));
    testing::ExpectInputError([&] { Sha256File(dir.File("missing")); }, {"missing"});
}

}  // namespace
}  // namespace holo
