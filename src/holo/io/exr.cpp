#include "holo/io/exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfThreading.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>

#include "holo/io/cleanup.h"
#include "holo/io/file.h"
#include "holo/util/error.h"

// The writer is the OpenEXR library; the reader is holo's own, bounds-checked against the
// bytes read (docs/robustness.md says why). File layout (OpenEXR "technical introduction" and
// file-layout documents): magic 20000630,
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

// The inverse of the writer's split and delta coding: each byte is its difference from the
// previous one, offset by 128, and even-indexed bytes come first, then odd ones.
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

namespace {

// OpenEXR writes into memory; the bytes then go to the file atomically (io/file.h), so that a
// failed write leaves nothing behind.
class MemoryStream : public Imf::OStream {
  public:
    MemoryStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override {
        if (pos_ + uint64_t(n) > bytes.size()) bytes.resize(std::size_t(pos_) + std::size_t(n));
        std::memcpy(bytes.data() + pos_, c, std::size_t(n));
        pos_ += uint64_t(n);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override { pos_ = pos; }

    std::vector<uint8_t> bytes;

  private:
    uint64_t pos_ = 0;
};

}  // namespace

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

    // The header's defaults are what holo wants: data and display window 0..w-1 x 0..h-1,
    // increasing y, aspect ratio 1, screen window centre 0 and width 1.
    Imf::Header header(width, height);
    header.compression() = options.compression == ExrCompression::None   ? Imf::NO_COMPRESSION
                           : options.compression == ExrCompression::Zips ? Imf::ZIPS_COMPRESSION
                                                                         : Imf::ZIP_COMPRESSION;
    const bool half = options.pixelType == ExrPixelType::Half;
    // The library writes a slice of the channel's own type: HALF channels get holo's rounding
    // (to nearest even, overflow to infinity) into a buffer of their own.
    std::vector<std::vector<uint16_t>> halves(half ? channels.size() : 0);
    Imf::FrameBuffer frame;
    for (std::size_t k = 0; k < channels.size(); ++k) {
        const ExrChannel& c = channels[k];
        header.channels().insert(c.name, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
        if (half) {
            halves[k].resize(c.plane->data.size());
            tbb::parallel_for(std::size_t(0), halves[k].size(), [&](std::size_t i) {
                halves[k][i] = FloatToHalf(c.plane->data[i]);
            });
            char* base = reinterpret_cast<char*>(halves[k].data());
            frame.insert(c.name, Imf::Slice(Imf::HALF, base, sizeof(uint16_t), sizeof(uint16_t) * std::size_t(width)));
        } else {
            // The library only reads the slice; its interface takes a char*.
            char* base = reinterpret_cast<char*>(const_cast<float*>(c.plane->data.data()));
            frame.insert(c.name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * std::size_t(width)));
        }
    }
    MemoryStream stream;
    try {
        // Blocks are compressed on the library's thread pool, as many as TBB may use.
        const int threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
        if (Imf::globalThreadCount() != threads) Imf::setGlobalThreadCount(threads);
        Imf::OutputFile file(stream, header, threads);
        file.setFrameBuffer(frame);
        file.writePixels(height);
    } catch (const std::exception& e) {
        ThrowInput("{}: cannot encode the EXR image ({})", UserPath(path), e.what());
    }
    WriteFileAtomically(path, [&](AtomicFile& file) { file.Write(stream.bytes.data(), stream.bytes.size()); });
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
