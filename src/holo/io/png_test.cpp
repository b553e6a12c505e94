#include "holo/io/png.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "holo/io/test_support.h"

namespace holo {
namespace {

using testing::ExpectInputError;
using testing::ScopedTempDir;

Image Pattern(int w, int h, int c, int depth) {
    Image image(w, h, c, depth);
    testing::Lcg lcg(7);
    for (std::size_t k = 0; k < image.SampleCount(); ++k) {
        uint64_t v = lcg.Next() >> 40;
        if (depth == 8)
            image.data8[k] = uint8_t(v);
        else
            image.data16[k] = uint16_t(v);
    }
    return image;
}

void ExpectSame(const Image& a, const Image& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.channels, b.channels);
    EXPECT_EQ(a.bitDepth, b.bitDepth);
    EXPECT_EQ(a.data8, b.data8);
    EXPECT_EQ(a.data16, b.data16);
}

TEST(Png, RoundTrip8And16BitGreyAndRgb) {
    ScopedTempDir dir;
    for (int channels : {1, 3})
        for (int depth : {8, 16}) {
            Image image = Pattern(37, 21, channels, depth);
            std::string path = dir.File("img.png");
            WritePng(path, image);
            ExpectSame(ReadPng(path), image);
            WritePng(path, image, {.compressionLevel = 1, .adaptiveFilter = false, .srgbChunk = true});
            ExpectSame(ReadPng(path), image);
            WritePng(path, image, {.compressionLevel = 1, .adaptiveFilter = false, .runsOnly = true});
            ExpectSame(ReadPng(path), image);
        }
    EXPECT_EQ(dir.Entries(), std::vector<std::string>{"img.png"});
}

// The PNG's IDAT chunks concatenated (the zlib stream), every chunk's CRC checked; `idat`
// counts them.
std::vector<uint8_t> IdatStream(const std::string& path, int* idat) {
    const std::vector<uint8_t> bytes = testing::ReadBytes(path);
    std::vector<uint8_t> stream;
    *idat = 0;
    for (std::size_t at = 8; at + 12 <= bytes.size();) {
        const uint32_t n = uint32_t(bytes[at]) << 24 | uint32_t(bytes[at + 1]) << 16 |
                           uint32_t(bytes[at + 2]) << 8 | bytes[at + 3];
        const std::string type(bytes.begin() + std::ptrdiff_t(at + 4),
                               bytes.begin() + std::ptrdiff_t(at + 8));
        const uint32_t crc = uint32_t(bytes[at + 8 + n]) << 24 | uint32_t(bytes[at + 9 + n]) << 16 |
                             uint32_t(bytes[at + 10 + n]) << 8 | bytes[at + 11 + n];
        EXPECT_EQ(crc, uint32_t(crc32(0L, bytes.data() + at + 4, n + 4))) << type;
        if (type == "IDAT") {
            stream.insert(stream.end(), bytes.begin() + std::ptrdiff_t(at + 8),
                          bytes.begin() + std::ptrdiff_t(at + 8 + n));
            ++*idat;
        }
        at += 12 + n;
    }
    return stream;
}

// Large 8-bit images without row filters (the phase maps' options) are written in bands
// compressed side by side (png.cpp "The parallel encoder"), each band deflated or, where a
// sample of it deflates by less than a 32nd, stored: libpng reads them back sample for sample
// (checking every chunk's CRC and the stream's Adler-32), and so does the test's own reading
// (the IDAT chunks concatenated, inflated by zlib, each row's filter byte 0), for a 1920 x 1080
// grey map (8 bands), an odd RGB size and rows wider than a band; at levels 1 and 6; noise (every
// band stored: the file at most the rows, 5 bytes a 64 KiB block and the chunks' 12 more), a
// gradient (every band deflated: under a tenth of the rows) and the two halves of an image one
// of each (between the two); zlib's default strategy and runs only (PngWriteOptions::runsOnly).
TEST(Png, LargeUnfilteredImagesInBands) {
    ScopedTempDir dir;
    enum class Content { Noise, Gradient, Halves };
    for (const auto& [w, h, c] :
         {std::array{1920, 1080, 1}, std::array{1037, 311, 3}, std::array{65536, 9, 1}})
        for (int level : {1, 6})
            for (Content content : {Content::Noise, Content::Gradient, Content::Halves})
                for (bool runs : {false, true}) {
                    Image image = Pattern(w, h, c, 8);
                    const std::size_t rowBytes = std::size_t(w) * std::size_t(c);
                    for (int j = 0; j < h; ++j)
                        if (content == Content::Gradient || (content == Content::Halves && j >= h / 2))
                            for (std::size_t i = 0; i < rowBytes; ++i)
                                image.data8[rowBytes * std::size_t(j) + i] =
                                    uint8_t((i / 97 + std::size_t(j) / 5) & 0xff);
                    const std::string path = dir.File("bands.png");
                    WritePng(path, image,
                             {.compressionLevel = level, .adaptiveFilter = false, .runsOnly = runs});
                    ExpectSame(ReadPng(path), image);
                    int idat = 0;
                    const std::vector<uint8_t> stream = IdatStream(path, &idat);
                    EXPECT_GT(idat, 3) << w << " x " << h;  // header, two bands at least, trailer
                    std::vector<uint8_t> raw((rowBytes + 1) * std::size_t(h));
                    uLongf size = uLongf(raw.size());
                    ASSERT_EQ(uncompress(raw.data(), &size, stream.data(), uLong(stream.size())), Z_OK);
                    ASSERT_EQ(size, raw.size());
                    for (int j = 0; j < h; ++j) {
                        ASSERT_EQ(raw[(rowBytes + 1) * std::size_t(j)], 0) << j;
                        ASSERT_EQ(0, std::memcmp(&raw[(rowBytes + 1) * std::size_t(j) + 1],
                                                 &image.data8[rowBytes * std::size_t(j)], rowBytes))
                            << j;
                    }
                    const double file = double(testing::ReadBytes(path).size()), rows = double(raw.size());
                    const std::string what = std::to_string(w) + " x " + std::to_string(h) + " level " +
                                             std::to_string(level) + " content " +
                                             std::to_string(int(content)) + (runs ? " runs only" : "");
                    if (content == Content::Noise) {
                        EXPECT_GE(file, rows) << what;
                        EXPECT_LE(file, rows + 5 * (rows / 65535 + 2 * idat) + 12 * idat + 60) << what;
                    } else if (content == Content::Gradient) {
                        EXPECT_LT(file, rows / 10) << what;
                    } else {
                        EXPECT_GT(file, 0.45 * rows) << what;
                        EXPECT_LT(file, 0.6 * rows) << what;
                    }
                }
}

// Every chunk of a PNG file: type and data, in file order.
std::vector<std::pair<std::string, std::vector<uint8_t>>> Chunks(const std::string& path) {
    const std::vector<uint8_t> bytes = testing::ReadBytes(path);
    std::vector<std::pair<std::string, std::vector<uint8_t>>> chunks;
    for (std::size_t at = 8; at + 12 <= bytes.size();) {
        const uint32_t n = uint32_t(bytes[at]) << 24 | uint32_t(bytes[at + 1]) << 16 | uint32_t(bytes[at + 2]) << 8 |
                           bytes[at + 3];
        chunks.emplace_back(std::string(bytes.begin() + std::ptrdiff_t(at + 4), bytes.begin() + std::ptrdiff_t(at + 8)),
                            std::vector<uint8_t>(bytes.begin() + std::ptrdiff_t(at + 8),
                                                 bytes.begin() + std::ptrdiff_t(at + 8 + n)));
        at += 12 + n;
    }
    return chunks;
}

// Large 8-bit images with adaptive row filters and the sRGB chunks (the reconstructions'
// options) are written in bands too: libpng reads them back sample for sample, and so does the
// test's own reading: the stream inflated by zlib, each row unfiltered here (PNG specification
// section 9, written out again), each row's filter the one of least sum of magnitudes of its
// bytes taken as signed (the first on a tie), as libpng chooses; the sRGB, gAMA and cHRM chunks
// before the first IDAT byte for byte as libpng writes them (a small image, which libpng
// writes); a smooth image takes Sub, Up, Average or Paeth and ends up smaller than unfiltered.
TEST(Png, LargeFilteredImagesInBands) {
    // Filter `type`'s prediction of a byte from a (left), b (above) and c (above left).
    auto Predict = [](int type, int a, int b, int c) {
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        const int paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
        return std::array<int, 5>{0, a, b, (a + b) / 2, paeth}[std::size_t(type)];
    };
    ScopedTempDir dir;
    WritePng(dir.File("small.png"), Pattern(5, 4, 3, 8), {.srgbChunk = true});
    std::vector<std::pair<std::string, std::vector<uint8_t>>> libpngColour;
    for (const auto& chunk : Chunks(dir.File("small.png")))
        if (chunk.first == "sRGB" || chunk.first == "gAMA" || chunk.first == "cHRM") libpngColour.push_back(chunk);
    ASSERT_EQ(libpngColour.size(), 3u);
    std::sort(libpngColour.begin(), libpngColour.end());
    for (const auto& [w, h, c] : {std::array{1920, 1080, 3}, std::array{1037, 311, 1}, std::array{65536, 9, 1}})
        for (int level : {1, 6})
            for (bool srgb : {false, true}) {
                Image image = Pattern(w, h, c, 8);
                const std::size_t rowBytes = std::size_t(w) * std::size_t(c), bpp = std::size_t(c);
                // Smooth above, noise in the last quarter of the rows.
                for (int j = 0; j < h - h / 4; ++j)
                    for (std::size_t i = 0; i < rowBytes; ++i)
                        image.data8[rowBytes * std::size_t(j) + i] =
                            uint8_t((i / bpp * 3 + std::size_t(j) * 5 + (i % bpp) * 40 + (i / bpp) * (i / bpp) / 4096) & 0xff);
                const std::string what =
                    std::to_string(w) + " x " + std::to_string(h) + " level " + std::to_string(level);
                const std::string path = dir.File("filtered.png"), plain = dir.File("plain.png");
                WritePng(path, image, {.compressionLevel = level, .srgbChunk = srgb});
                WritePng(plain, image, {.compressionLevel = level, .adaptiveFilter = false});
                ExpectSame(ReadPng(path), image);
                EXPECT_LT(testing::ReadBytes(path).size(), testing::ReadBytes(plain).size()) << what;

                const auto chunks = Chunks(path);
                std::vector<std::pair<std::string, std::vector<uint8_t>>> colour;
                for (const auto& chunk : chunks) {
                    if (chunk.first == "IDAT") break;
                    if (chunk.first == "sRGB" || chunk.first == "gAMA" || chunk.first == "cHRM") colour.push_back(chunk);
                }
                std::sort(colour.begin(), colour.end());
                if (srgb)
                    EXPECT_EQ(colour, libpngColour) << what;
                else
                    EXPECT_TRUE(colour.empty()) << what;

                int idat = 0;
                const std::vector<uint8_t> stream = IdatStream(path, &idat);
                EXPECT_GT(idat, 3) << what;
                std::vector<uint8_t> raw((rowBytes + 1) * std::size_t(h));
                uLongf size = uLongf(raw.size());
                ASSERT_EQ(uncompress(raw.data(), &size, stream.data(), uLong(stream.size())), Z_OK);
                ASSERT_EQ(size, raw.size());
                std::vector<uint8_t> row(rowBytes), previous(rowBytes, 0);
                std::array<int, 5> used{};
                for (int j = 0; j < h; ++j) {
                    const uint8_t type = raw[(rowBytes + 1) * std::size_t(j)];
                    ASSERT_LE(type, 4) << j;
                    ++used[type];
                    const uint8_t* f = &raw[(rowBytes + 1) * std::size_t(j) + 1];
                    std::array<uint64_t, 5> sums{};
                    for (std::size_t i = 0; i < rowBytes; ++i) {
                        row[i] = uint8_t(f[i] + Predict(type, i >= bpp ? row[i - bpp] : 0, previous[i],
                                                        i >= bpp ? previous[i - bpp] : 0));
                        // The row's raw byte (known only now, for this i) under each filter.
                        const int x = image.data8[rowBytes * std::size_t(j) + i];
                        const int ra = i >= bpp ? image.data8[rowBytes * std::size_t(j) + i - bpp] : 0;
                        const int rb = j > 0 ? image.data8[rowBytes * std::size_t(j - 1) + i] : 0;
                        const int rc = j > 0 && i >= bpp ? image.data8[rowBytes * std::size_t(j - 1) + i - bpp] : 0;
                        for (int t = 0; t < 5; ++t) {
                            const uint8_t v = uint8_t(x - Predict(t, ra, rb, rc));
                            sums[t] += v < 128 ? v : 256 - v;
                        }
                    }
                    ASSERT_EQ(0, std::memcmp(row.data(), &image.data8[rowBytes * std::size_t(j)], rowBytes)) << what << " row " << j;
                    ASSERT_EQ(std::min_element(sums.begin(), sums.end()) - sums.begin(), type) << what << " row " << j;
                    previous = row;
                }
                EXPECT_GT(used[1] + used[2] + used[3] + used[4], h / 2) << what;
            }
}

// Separate planes (a phase map's levels, the three maps the packed RGB file holds) make the
// same file, byte for byte, as the Image they interleave into: large ones through the band
// encoder (reading each row interleaved, the filters' row above too), small ones through libpng.
TEST(Png, PlanesWriteTheInterleavedImagesFile) {
    ScopedTempDir dir;
    for (const auto& [w, h] : {std::array{1920, 1080}, std::array{37, 21}, std::array{1037, 311}})
        for (int channels : {1, 2, 3})
            for (bool adaptive : {false, true}) {
                const Image image = Pattern(w, h, channels, 8);
                std::vector<std::vector<uint8_t>> planes(std::size_t(channels),
                                                         std::vector<uint8_t>(std::size_t(w) * std::size_t(h)));
                for (std::size_t k = 0; k < planes[0].size(); ++k)
                    for (int c = 0; c < channels; ++c)
                        planes[std::size_t(c)][k] = image.data8[k * std::size_t(channels) + std::size_t(c)];
                PlanarImage8 planar{w, h, {}};
                for (const auto& plane : planes) planar.planes.emplace_back(plane);
                const PngWriteOptions options{.compressionLevel = 1, .adaptiveFilter = adaptive, .runsOnly = !adaptive};
                WritePng(dir.File("image.png"), image, options);
                WritePng(dir.File("planes.png"), planar, options);
                EXPECT_EQ(testing::ReadBytes(dir.File("planes.png")), testing::ReadBytes(dir.File("image.png")))
                    << w << " x " << h << " x " << channels << (adaptive ? " adaptive" : "");
                if (channels != 2) ExpectSame(ReadPng(dir.File("planes.png")), image);  // reading drops alpha
            }
}

// Files written by another encoder (Pillow 9.4), so that byte order and the conversions are
// checked against an independent writer, not only against our own.
TEST(Png, ReadsForeignPaletteAlphaAndLowBitDepth) {
    ScopedTempDir dir;
    // 3 x 2, 2-bit palette {(10,20,30), (200,100,50), (0,255,128)}, indices 0 1 2 / 2 1 0.
    const std::vector<uint8_t> palette = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
        0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02, 0x02, 0x03, 0x00, 0x00, 0x00, 0xe0, 0x1a, 0x8e,
        0x89, 0x00, 0x00, 0x00, 0x0c, 0x50, 0x4c, 0x54, 0x45, 0x0a, 0x14, 0x1e, 0xc8, 0x64, 0x32, 0x00,
        0xff, 0x80, 0x00, 0x00, 0x00, 0xb7, 0xe9, 0x13, 0x38, 0x00, 0x00, 0x00, 0x0c, 0x49, 0x44, 0x41,
        0x54, 0x78, 0x9c, 0x63, 0x90, 0x60, 0x98, 0x00, 0x00, 0x00, 0xdc, 0x00, 0xa9, 0x6c, 0xe7, 0xc0,
        0x23, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    testing::WriteBytes(dir.File("p.png"), palette);
    Image p = ReadPng(dir.File("p.png"));
    ASSERT_EQ(p.channels, 3);
    ASSERT_EQ(p.bitDepth, 8);
    EXPECT_EQ(p.data8, (std::vector<uint8_t>{10, 20, 30, 200, 100, 50, 0, 255, 128, 0, 255, 128, 200, 100, 50,
                                             10, 20, 30}));

    // 3 x 2 grey+alpha: grey 0 128 255 / 1 3 5 (alpha dropped).
    const std::vector<uint8_t> greyAlpha = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
        0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02, 0x08, 0x04, 0x00, 0x00, 0x00, 0x37, 0x7d, 0xae,
        0x91, 0x00, 0x00, 0x00, 0x16, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0xf8, 0xdf, 0xc0,
        0xf0, 0x9f, 0x9d, 0x91, 0x91, 0x89, 0x89, 0x89, 0x89, 0x09, 0x00, 0x1a, 0xdc, 0x02, 0x92, 0x8f,
        0x60, 0xc8, 0xaf, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    testing::WriteBytes(dir.File("la.png"), greyAlpha);
    Image la = ReadPng(dir.File("la.png"));
    ASSERT_EQ(la.channels, 1);
    EXPECT_EQ(la.data8, (std::vector<uint8_t>{0, 128, 255, 1, 3, 5}));

    // 2 x 2 RGBA: (1,2,3,4) (5,6,7,8) / (9,10,11,12) (250,251,252,253).
    const std::vector<uint8_t> rgba = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
        0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x06, 0x00, 0x00, 0x00, 0x72, 0xb6, 0x0d, 0x24, 0x00,
        0x00, 0x00, 0x1a, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x64, 0x64, 0x62, 0x66, 0x61, 0x61, 0x61,
        0x61, 0x61, 0xe0, 0xe4, 0xe2, 0xe6, 0xf9, 0xf5, 0xfb, 0xcf, 0x5f, 0x00, 0x0c, 0x4c, 0x04, 0x34, 0xea,
        0xb0, 0x14, 0x5d, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    testing::WriteBytes(dir.File("rgba.png"), rgba);
    Image c = ReadPng(dir.File("rgba.png"));
    ASSERT_EQ(c.channels, 3);
    EXPECT_EQ(c.data8, (std::vector<uint8_t>{1, 2, 3, 5, 6, 7, 9, 10, 11, 250, 251, 252}));

    // 3 x 2 16-bit grey: 0x0102 0xfffe 0x8000 / 1 256 65535.
    const std::vector<uint8_t> grey16 = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
        0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x02, 0x10, 0x00, 0x00, 0x00, 0x00, 0xe8, 0x8f, 0xe5,
        0x85, 0x00, 0x00, 0x00, 0x16, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0x64, 0xfa, 0xff,
        0xaf, 0x81, 0x81, 0x81, 0x81, 0x91, 0x91, 0xe1, 0xff, 0x7f, 0x00, 0x1c, 0x9a, 0x04, 0x81, 0xbc,
        0xf1, 0x56, 0x86, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    testing::WriteBytes(dir.File("g16.png"), grey16);
    Image g = ReadPng(dir.File("g16.png"));
    ASSERT_EQ(g.bitDepth, 16);
    EXPECT_EQ(g.data16, (std::vector<uint16_t>{0x0102, 0xfffe, 0x8000, 1, 256, 65535}));

    // 10 x 2 1-bit grey: 1 0 1 1 0 0 0 1 1 1 / 0 ... 0 1, expanded to 0 / 255.
    const std::vector<uint8_t> bit1 = {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d,
                                       0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00, 0x0a, 0x00, 0x00, 0x00, 0x02,
                                       0x01, 0x00, 0x00, 0x00, 0x00, 0x49, 0x1a, 0x70, 0x7d, 0x00, 0x00, 0x00,
                                       0x0e, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xdc, 0xc8, 0xcf, 0xc0,
                                       0xe0, 0x00, 0x00, 0x03, 0xfd, 0x01, 0x02, 0xaf, 0xec, 0x2c, 0xec, 0x00,
                                       0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    testing::WriteBytes(dir.File("b1.png"), bit1);
    Image b = ReadPng(dir.File("b1.png"));
    ASSERT_EQ(b.channels, 1);
    ASSERT_EQ(b.bitDepth, 8);
    EXPECT_EQ(b.data8, (std::vector<uint8_t>{255, 0, 255, 255, 0, 0, 0, 255, 255, 255,
                                             0,   0, 0,   0,   0, 0, 0, 0,   0,   255}));
}

TEST(Png, BadInputNamesFile) {
    ScopedTempDir dir;
    std::string missing = dir.File("missing.png");
    ExpectInputError([&] { ReadPng(missing); }, {missing, "no such file"});

    std::string notPng = dir.File("not.png");
    testing::WriteText(notPng, "GIF89a....");
    ExpectInputError([&] { ReadPng(notPng); }, {notPng, "not a PNG"});

    Image image = Pattern(64, 64, 3, 8);
    std::string good = dir.File("good.png");
    WritePng(good, image, {.compressionLevel = 0});
    auto bytes = testing::ReadBytes(good);
    for (std::size_t keep :
         {std::size_t(8), std::size_t(20), std::size_t(40), bytes.size() / 2, bytes.size() - 5}) {
        std::string cut = dir.File("cut.png");
        testing::WriteBytes(cut, std::vector<uint8_t>(bytes.begin(), bytes.begin() + keep));
        ExpectInputError([&] { ReadPng(cut); }, {cut});
    }
    // A flipped byte inside the image data: a CRC error, reported, not a crash.
    bytes[bytes.size() / 2] ^= 0x55;
    std::string corrupt = dir.File("corrupt.png");
    testing::WriteBytes(corrupt, bytes);
    ExpectInputError([&] { ReadPng(corrupt); }, {corrupt});
}

// A header that promises 65536 x 60000 pixels in a 77-byte file: refused before allocation.
TEST(Png, ImplausibleDimensionsAreRefused) {
    ScopedTempDir dir;
    std::vector<uint8_t> bytes = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
    auto chunk = [&](const char* type, std::vector<uint8_t> data) {
        for (int b = 3; b >= 0; --b) bytes.push_back(uint8_t(data.size() >> (8 * b)));
        std::vector<uint8_t> body(type, type + 4);
        body.insert(body.end(), data.begin(), data.end());
        bytes.insert(bytes.end(), body.begin(), body.end());
        uLong crc = crc32(0, body.data(), uInt(body.size()));
        for (int b = 3; b >= 0; --b) bytes.push_back(uint8_t(crc >> (8 * b)));
    };
    chunk("IHDR", {0, 1, 0, 0, 0, 0, 0xea, 0x60, 8, 0, 0, 0, 0});
    chunk("IDAT", {0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01});
    chunk("IEND", {});
    std::string path = dir.File("huge.png");
    testing::WriteBytes(path, bytes);
    ExpectInputError([&] { ReadPng(path); }, {path, "does not fit the file size"});
}

TEST(Png, FailedWriteLeavesNoFile) {
    ScopedTempDir dir;
    std::string path = dir.File("missing-dir/phase.png");
    ExpectInputError([&] { WritePng(path, Pattern(4, 4, 1, 8)); }, {path});
    EXPECT_TRUE(dir.Entries().empty());
}

TEST(Png, PlanesAndSrgb) {
    // IEC 61966-2-1 reference points: encode(0.0031308) = 0.04045, encode(0.5) = 0.735357,
    // encode(0.18) = 0.461356 (computed with the formula in double precision).
    EXPECT_NEAR(SrgbEncode(0.0031308), 0.0404499, 1e-6);
    EXPECT_NEAR(SrgbEncode(0.5), 0.735357, 1e-6);
    EXPECT_NEAR(SrgbEncode(0.18), 0.461356, 1e-6);
    EXPECT_EQ(SrgbEncode(-1.0), 0.0);
    EXPECT_EQ(SrgbEncode(2.0), 1.0);
    for (double v = 0.0; v <= 1.0; v += 1.0 / 1024) EXPECT_NEAR(SrgbDecode(SrgbEncode(v)), v, 1e-12);

    RealPlane r(5, 3), g(5, 3), b(5, 3);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 5; ++i) {
            r(i, j) = float(i) / 4.0f;
            g(i, j) = float(j) / 2.0f;
            b(i, j) = 0.25f;
        }
    std::vector<RealPlane> planes{r, g, b};
    for (int depth : {8, 16})
        for (Transfer transfer : {Transfer::Linear, Transfer::Srgb}) {
            Image image = ImageFromPlanes(planes, depth, transfer);
            ASSERT_EQ(image.channels, 3);
            auto back = PlanesFromImage(image, transfer);
            const double step = 1.0 / image.MaxValue();
            // Quantisation error: half a step, magnified by the sRGB slope (at most 12.92 near 0).
            double tolerance = transfer == Transfer::Linear ? 0.5 * step + 1e-7 : 0.5 * step * 12.92;
            for (int c = 0; c < 3; ++c)
                for (std::size_t k = 0; k < planes[c].size(); ++k)
                    EXPECT_NEAR(back[c].data[k], planes[c].data[k], tolerance);
        }
    Image srgb = ImageFromPlanes(std::span(planes.data(), 1), 8, Transfer::Srgb);
    EXPECT_EQ(srgb.data8[2], 188);  // round(255 * 0.735357) = 188 for linear 0.5
}

}  // namespace
}  // namespace holo
