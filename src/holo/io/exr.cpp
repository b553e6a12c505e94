#include "holo/io/exr.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>

#include "holo/io/cleanup.h"
#include "holo/io/file.h"
#include "holo/util/error.h"

// File layout (OpenEXR "technical introduction" and file-layout documents): magic 20000630,
// version 2 with flag bits; the header as (name, type, size, value) attributes ending with an
// empty name; an offset table with one uint64 per scanline block; then each block as
// int32 y, int32 byte count, and the pixels, line by line, channel by channel in name order.
// ZIP and RLE first split the bytes into even and odd halves and delta-code them (+128).

static_assert(std::endian::native == std::endian::little, "holo's EXR code assumes a little-endian host");

namespace holo {
namespace {

constexpr uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr uint32_t kTiledFlag = 0x200, kLongNamesFlag = 0x400, kDeepFlag = 0x800, kMultipartFlag = 0x1000;
constexpr int64_t kMaxDimension = 65536;
constexpr int64_t kMaxPixels = int64_t(1) << 28;

int LinesPerBlock(ExrCompression compression) { return compression == ExrCompression::Zip ? 16 : 1; }
std::size_t SampleSize(ExrPixelType type) { return type == ExrPixelType::Half ? 2 : 4; }

// Even-indexed bytes first, then odd ones; then each byte replaced by its difference from
// the previous one, offset by 128.
void PredictAndSplit(const uint8_t* raw, std::size_t n, uint8_t* out) {
    const std::size_t half = (n + 1) / 2;
    for (std::size_t i = 0; i < n; ++i) out[(i & 1) ? half + i / 2 : i / 2] = raw[i];
    for (std::size_t i = n; i-- > 1;) out[i] = uint8_t(out[i] - out[i - 1] + 128);
}

void UnpredictAndMerge(uint8_t* coded, std::size_t n, uint8_t* raw) {
    for (std::size_t i = 1; i < n; ++i) coded[i] = uint8_t(coded[i - 1] + coded[i] - 128);
    const std::size_t half = (n + 1) / 2;
    for (std::size_t i = 0; i < n; ++i) raw[i] = coded[(i & 1) ? half + i / 2 : i / 2];
}

// OpenEXR RLE: a signed count byte; negative -n: n literal bytes follow; else one byte
// repeated count + 1 times. False when the data is malformed.
bool RleDecode(const uint8_t* in, std::size_t inSize, uint8_t* out, std::size_t outSize) {
    std::size_t i = 0, o = 0;
    while (i < inSize) {
        int count = int8_t(in[i++]);
        if (count < 0) {
            std::size_t n = std::size_t(-count);
            if (n > inSize - i || n > outSize - o) return false;
            std::memcpy(out + o, in + i, n);
            i += n, o += n;
        } else {
            std::size_t n = std::size_t(count) + 1;
            if (i >= inSize || n > outSize - o) return false;
            std::memset(out + o, in[i++], n);
            o += n;
        }
    }
    return o == outSize;
}

template <typename T>
void Append(std::vector<uint8_t>& out, T value) {
    const std::size_t n = out.size();
    out.resize(n + sizeof(T));
    std::memcpy(out.data() + n, &value, sizeof(T));
}

void AppendAttribute(std::vector<uint8_t>& out, const char* name, const char* type,
                     const std::vector<uint8_t>& value) {
    out.insert(out.end(), name, name + std::strlen(name) + 1);
    out.insert(out.end(), type, type + std::strlen(type) + 1);
    Append<int32_t>(out, int32_t(value.size()));
    out.insert(out.end(), value.begin(), value.end());
}

const char* CompressionName(uint8_t c) {
    static const char* names[] = {"NONE",  "RLE", "ZIPS", "ZIP",  "PIZ",
                                  "PXR24", "B44", "B44A", "DWAA", "DWAB"};
    return c < 10 ? names[c] : "unknown";
}

// Bounds-checked little-endian reads of the whole file.
class Reader {
  public:
    Reader(const std::string& path, const std::vector<uint8_t>& bytes) : path_(path), bytes_(bytes) {}

    [[noreturn]] void Fail(const std::string& what) const {
        ThrowInput("{}: bad EXR file ({})", path_, what);
    }
    std::size_t Position() const { return pos_; }
    void Seek(uint64_t pos) {
        if (pos > bytes_.size()) Fail("offset past the end of the file");
        pos_ = std::size_t(pos);
    }
    void Need(std::size_t n, const char* what) const {
        if (n > bytes_.size() - pos_) Fail(fmt::format("truncated {}", what));
    }
    template <typename T>
    T Read(const char* what) {
        Need(sizeof(T), what);
        T value;
        std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        return value;
    }
    std::string Name(std::size_t maxLength, const char* what) {
        std::size_t end = pos_;
        while (end < bytes_.size() && bytes_[end] != 0 && end - pos_ <= maxLength) ++end;
        if (end == bytes_.size()) Fail(fmt::format("truncated {}", what));
        if (end - pos_ > maxLength) Fail(fmt::format("{} longer than {} bytes", what, maxLength));
        std::string name(reinterpret_cast<const char*>(bytes_.data()) + pos_, end - pos_);
        pos_ = end + 1;
        return name;
    }
    const uint8_t* Data() const { return bytes_.data() + pos_; }
    void Skip(std::size_t n, const char* what) {
        Need(n, what);
        pos_ += n;
    }

  private:
    const std::string& path_;
    const std::vector<uint8_t>& bytes_;
    std::size_t pos_ = 0;
};

}  // namespace

uint16_t FloatToHalf(float value) {
    const uint32_t f = std::bit_cast<uint32_t>(value);
    const uint32_t sign = (f >> 16) & 0x8000u;
    const int exponent = int((f >> 23) & 0xffu);
    uint32_t mantissa = f & 0x7fffffu;
    if (exponent == 255) return uint16_t(sign | 0x7c00u | (mantissa ? 0x200u | (mantissa >> 13) : 0u));
    const int e = exponent - 127 + 15;
    if (e >= 31) return uint16_t(sign | 0x7c00u);
    if (e <= 0) {
        if (e < -10) return uint16_t(sign);
        mantissa |= 0x800000u;
        const int shift = 14 - e;
        uint32_t half = mantissa >> shift;
        const uint32_t rest = mantissa & ((1u << shift) - 1u), halfway = 1u << (shift - 1);
        if (rest > halfway || (rest == halfway && (half & 1u))) ++half;
        return uint16_t(sign | half);
    }
    uint32_t half = uint32_t(e) << 10 | mantissa >> 13;
    const uint32_t rest = mantissa & 0x1fffu;
    if (rest > 0x1000u || (rest == 0x1000u && (half & 1u)))
        ++half;  // a carry rounds up the exponent, to inf at most
    return uint16_t(sign | half);
}

float HalfToFloat(uint16_t half) {
    const uint32_t sign = uint32_t(half & 0x8000u) << 16;
    const uint32_t exponent = (half >> 10) & 0x1fu, mantissa = half & 0x3ffu;
    if (exponent == 0) {
        float magnitude = float(mantissa) * 5.9604644775390625e-8f;  // 2^-24
        return sign ? -magnitude : magnitude;
    }
    if (exponent == 31) return std::bit_cast<float>(sign | 0x7f800000u | mantissa << 13);
    return std::bit_cast<float>(sign | (exponent + 112) << 23 | mantissa << 13);
}

const RealPlane* ExrImage::Find(std::string_view name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return &planes[k];
    return nullptr;
}

void WriteExr(const std::string& path, std::span<const ExrChannel> channels, const ExrWriteOptions& options) {
    HOLO_CHECK(!channels.empty());
    HOLO_CHECK(options.pixelType == ExrPixelType::Half || options.pixelType == ExrPixelType::Float);
    HOLO_CHECK(options.compression == ExrCompression::None || options.compression == ExrCompression::Zips ||
               options.compression == ExrCompression::Zip);
    const int width = channels[0].plane->width, height = channels[0].plane->height;
    for (const ExrChannel& c : channels) {
        HOLO_CHECK(c.plane->width == width && c.plane->height == height);
        HOLO_CHECK(!c.name.empty() && c.name.size() <= 31);
    }
    if (width < 1 || height < 1) ThrowInput("{}: cannot write a {} x {} EXR image", UserPath(path), width, height);
    std::vector<ExrChannel> sorted(channels.begin(), channels.end());
    std::sort(sorted.begin(), sorted.end(),
              [](const ExrChannel& a, const ExrChannel& b) { return a.name < b.name; });

    // Header.
    std::vector<uint8_t> head(kMagic, kMagic + 4);
    Append<uint32_t>(head, 2);
    std::vector<uint8_t> chlist;
    for (const ExrChannel& c : sorted) {
        chlist.insert(chlist.end(), c.name.begin(), c.name.end());
        chlist.push_back(0);
        Append<int32_t>(chlist, int32_t(options.pixelType));
        Append<uint32_t>(chlist, 0);  // pLinear and three reserved bytes
        Append<int32_t>(chlist, 1);   // x sampling
        Append<int32_t>(chlist, 1);   // y sampling
    }
    chlist.push_back(0);
    AppendAttribute(head, "channels", "chlist", chlist);
    AppendAttribute(head, "compression", "compression", {uint8_t(options.compression)});
    std::vector<uint8_t> window;
    for (int32_t v : {0, 0, width - 1, height - 1}) Append<int32_t>(window, v);
    AppendAttribute(head, "dataWindow", "box2i", window);
    AppendAttribute(head, "displayWindow", "box2i", window);
    AppendAttribute(head, "lineOrder", "lineOrder", {0});  // increasing y
    std::vector<uint8_t> one;
    Append<float>(one, 1.0f);
    AppendAttribute(head, "pixelAspectRatio", "float", one);
    std::vector<uint8_t> centre;
    Append<float>(centre, 0.0f), Append<float>(centre, 0.0f);
    AppendAttribute(head, "screenWindowCenter", "v2f", centre);
    AppendAttribute(head, "screenWindowWidth", "float", one);
    head.push_back(0);

    // Scanline blocks, encoded in parallel.
    const int lines = LinesPerBlock(options.compression);
    const int blocks = (height + lines - 1) / lines;
    const std::size_t sampleSize = SampleSize(options.pixelType);
    std::vector<std::vector<uint8_t>> chunks(blocks);
    tbb::parallel_for(0, blocks, [&](int block) {
        const int y0 = block * lines, y1 = std::min(height, y0 + lines);
        std::vector<uint8_t> raw(std::size_t(y1 - y0) * sorted.size() * width * sampleSize);
        uint8_t* out = raw.data();
        for (int y = y0; y < y1; ++y)
            for (const ExrChannel& c : sorted) {
                const float* row = c.plane->data.data() + std::size_t(y) * width;
                for (int x = 0; x < width; ++x) {
                    if (options.pixelType == ExrPixelType::Half) {
                        uint16_t h = FloatToHalf(row[x]);
                        std::memcpy(out, &h, 2);
                    } else {
                        std::memcpy(out, &row[x], 4);
                    }
                    out += sampleSize;
                }
            }
        std::vector<uint8_t>& chunk = chunks[block];
        Append<int32_t>(chunk, y0);
        Append<int32_t>(chunk, 0);  // size, filled below
        if (options.compression == ExrCompression::None) {
            chunk.insert(chunk.end(), raw.begin(), raw.end());
        } else {
            std::vector<uint8_t> coded(raw.size());
            PredictAndSplit(raw.data(), raw.size(), coded.data());
            uLongf packedSize = compressBound(uLong(coded.size()));
            chunk.resize(8 + packedSize);
            int status = compress2(chunk.data() + 8, &packedSize, coded.data(), uLong(coded.size()), 4);
            HOLO_CHECK_MSG(status == Z_OK, "zlib compress2 failed");
            // EXR stores a block raw when compression does not make it smaller.
            if (packedSize >= raw.size()) {
                chunk.resize(8);
                chunk.insert(chunk.end(), raw.begin(), raw.end());
            } else {
                chunk.resize(8 + packedSize);
            }
        }
        int32_t size = int32_t(chunk.size() - 8);
        std::memcpy(chunk.data() + 4, &size, 4);
    });

    std::vector<uint8_t> offsets;
    uint64_t offset = head.size() + 8 * uint64_t(blocks);
    for (const auto& chunk : chunks) Append<uint64_t>(offsets, offset), offset += chunk.size();
    WriteFileAtomically(path, [&](AtomicFile& file) {
        file.Write(head.data(), head.size());
        file.Write(offsets.data(), offsets.size());
        for (const auto& chunk : chunks) file.Write(chunk.data(), chunk.size());
    });
}

void WriteExrRgb(const std::string& path, const RealPlane& r, const RealPlane& g, const RealPlane& b,
                 const ExrWriteOptions& options) {
    const ExrChannel channels[3] = {{"R", &r}, {"G", &g}, {"B", &b}};
    WriteExr(path, channels, options);
}

ExrImage ReadExr(const std::string& path) {
    std::vector<uint8_t> bytes = ReadFileBytes(path);
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 4) != 0)
        ThrowInput("{}: not an EXR file (bad magic)", path);
    Reader in(path, bytes);
    in.Skip(4, "magic");
    const uint32_t version = in.Read<uint32_t>("version");
    if ((version & 0xff) != 2) in.Fail(fmt::format("version {} (2 expected)", version & 0xff));
    if (version & kTiledFlag) ThrowInput("{}: tiled EXR files are not supported (write scanlines)", path);
    if (version & kDeepFlag) ThrowInput("{}: deep EXR files are not supported", path);
    if (version & kMultipartFlag) ThrowInput("{}: multi-part EXR files are not supported", path);
    const std::size_t maxName = (version & kLongNamesFlag) ? 255 : 31;

    // Header attributes.
    ExrImage image;
    bool haveChannels = false, haveCompression = false, haveWindow = false;
    int32_t window[4] = {0, 0, 0, 0};
    uint8_t compression = 0;
    for (;;) {
        std::string name = in.Name(maxName, "attribute name");
        if (name.empty()) break;
        std::string type = in.Name(maxName, "attribute type");
        int32_t size = in.Read<int32_t>("attribute size");
        if (size < 0) in.Fail(fmt::format("attribute '{}' has size {}", Printable(name), size));
        in.Need(std::size_t(size), "attribute value");
        const std::size_t end = in.Position() + std::size_t(size);
        if (name == "channels") {
            if (type != "chlist") in.Fail("attribute 'channels' is not a chlist");
            for (;;) {
                std::string channel = in.Name(maxName, "channel name");
                if (channel.empty()) break;
                int32_t pixelType = in.Read<int32_t>("channel");
                in.Skip(4, "channel");
                int32_t xSampling = in.Read<int32_t>("channel"), ySampling = in.Read<int32_t>("channel");
                if (pixelType < 0 || pixelType > 2)
                    in.Fail(fmt::format("channel '{}' has pixel type {}", Printable(channel), pixelType));
                if (xSampling != 1 || ySampling != 1)
                    ThrowInput("{}: EXR channel '{}' is subsampled ({} x {}), not supported", path,
                               Printable(channel), xSampling, ySampling);
                if (image.names.size() >= 64) in.Fail("more than 64 channels");
                image.names.push_back(channel);
                image.types.push_back(ExrPixelType(pixelType));
            }
            if (in.Position() != end) in.Fail("attribute 'channels' has the wrong size");
            haveChannels = true;
        } else if (name == "compression") {
            if (size != 1) in.Fail("attribute 'compression' has the wrong size");
            compression = in.Read<uint8_t>("compression");
            if (compression > 3)
                ThrowInput("{}: EXR compression {} is not supported (NONE, RLE, ZIPS or ZIP)", path,
                           CompressionName(compression));
            haveCompression = true;
        } else if (name == "dataWindow") {
            if (size != 16) in.Fail("attribute 'dataWindow' has the wrong size");
            for (int32_t& v : window) v = in.Read<int32_t>("dataWindow");
            haveWindow = true;
        } else if (name == "type" && size > 0) {
            std::string value(reinterpret_cast<const char*>(in.Data()), std::size_t(size));
            if (value.find("scanlineimage") != 0)
                ThrowInput("{}: EXR part type '{}' is not supported", path, Printable(value.c_str()));
        }
        in.Seek(end);
    }
    if (!haveChannels) in.Fail("no 'channels' attribute");
    if (!haveCompression) in.Fail("no 'compression' attribute");
    if (!haveWindow) in.Fail("no 'dataWindow' attribute");
    if (image.names.empty()) in.Fail("no channels");
    const int64_t width = int64_t(window[2]) - window[0] + 1, height = int64_t(window[3]) - window[1] + 1;
    if (width < 1 || height < 1 || width > kMaxDimension || height > kMaxDimension ||
        width * height > kMaxPixels)
        in.Fail(fmt::format("data window ({}, {}) - ({}, {})", window[0], window[1], window[2], window[3]));
    image.width = int(width), image.height = int(height);
    image.compression = ExrCompression(compression);
    // Neither zlib (at most 1032:1) nor RLE (64:1) packs more than that: a window larger than
    // the file can hold is refused before the planes are allocated.
    uint64_t pixelBytes = 0;
    for (ExrPixelType t : image.types) pixelBytes += SampleSize(t) * uint64_t(width) * uint64_t(height);
    if (pixelBytes > 1100 * uint64_t(bytes.size()) + (1u << 20))
        in.Fail(fmt::format("a {} x {} data window of {} channels does not fit a file of {} bytes", width,
                            height, image.names.size(), bytes.size()));
    image.planes.assign(image.names.size(), RealPlane(image.width, image.height));

    // Offset table and scanline blocks.
    const int lines = LinesPerBlock(image.compression);
    const int64_t blocks = (height + lines - 1) / lines;
    std::vector<uint64_t> offsets(blocks);
    for (uint64_t& o : offsets) o = in.Read<uint64_t>("offset table");
    std::size_t lineBytes = 0;
    for (ExrPixelType t : image.types) lineBytes += SampleSize(t) * std::size_t(width);
    std::vector<bool> seen(blocks, false);
    std::vector<uint8_t> raw, coded;
    for (int64_t b = 0; b < blocks; ++b) {
        in.Seek(offsets[b]);
        int32_t y = in.Read<int32_t>("scanline block");
        int32_t dataSize = in.Read<int32_t>("scanline block");
        const int64_t row = int64_t(y) - window[1];
        if (row < 0 || row >= height || row % lines)
            in.Fail(fmt::format("scanline block {} starts at y = {}", b, y));
        const int64_t block = row / lines;
        if (seen[block]) in.Fail(fmt::format("scanline block at y = {} appears twice", y));
        seen[block] = true;
        const int rows = int(std::min<int64_t>(lines, height - row));
        const std::size_t expected = lineBytes * std::size_t(rows);
        if (dataSize < 0 || std::size_t(dataSize) > expected)
            in.Fail(fmt::format("scanline block at y = {} has {} bytes, at most {} expected", y, dataSize,
                                expected));
        in.Need(std::size_t(dataSize), "scanline block");
        const uint8_t* data = in.Data();
        raw.resize(expected);
        if (std::size_t(dataSize) == expected) {
            std::memcpy(raw.data(), data, expected);  // stored raw (always so for NONE)
        } else if (image.compression == ExrCompression::None) {
            in.Fail(fmt::format("scanline block at y = {} is short", y));
        } else {
            coded.resize(expected);
            bool ok;
            if (image.compression == ExrCompression::Rle) {
                ok = RleDecode(data, std::size_t(dataSize), coded.data(), expected);
            } else {
                uLongf size = uLongf(expected);
                ok = uncompress(coded.data(), &size, data, uLong(dataSize)) == Z_OK && size == expected;
            }
            if (!ok) in.Fail(fmt::format("scanline block at y = {} does not decompress", y));
            UnpredictAndMerge(coded.data(), expected, raw.data());
        }
        const uint8_t* p = raw.data();
        for (int r = 0; r < rows; ++r)
            for (std::size_t c = 0; c < image.names.size(); ++c) {
                float* out = image.planes[c].data.data() + std::size_t(row + r) * std::size_t(width);
                for (int64_t x = 0; x < width; ++x) {
                    switch (image.types[c]) {
                        case ExrPixelType::Half: {
                            uint16_t h;
                            std::memcpy(&h, p, 2), p += 2;
                            out[x] = HalfToFloat(h);
                            break;
                        }
                        case ExrPixelType::Float:
                            std::memcpy(&out[x], p, 4), p += 4;
                            break;
                        case ExrPixelType::Uint: {
                            uint32_t u;
                            std::memcpy(&u, p, 4), p += 4;
                            out[x] = float(u);
                            break;
                        }
                    }
                }
            }
    }
    return image;
}

}  // namespace holo
