#include "holo/io/png.h"

#include <png.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include "holo/io/cleanup.h"
#include "holo/io/file.h"
#include "holo/util/error.h"
#include "holo/util/huge_pages.h"

// libpng reports errors by longjmp. Each function below that calls setjmp keeps all state
// that changes after it in objects owned by its caller, so nothing local is indeterminate
// after the jump, and no C++ frame with destructors is skipped (only libpng's C frames).

namespace holo {
namespace {

constexpr uint32_t kMaxDimension = 65536;
constexpr uint64_t kMaxBytes = uint64_t(1) << 32;

struct PngStatus {
    char message[256] = "";
};

void OnError(png_structp png, png_const_charp message) {
    auto* status = static_cast<PngStatus*>(png_get_error_ptr(png));
    std::snprintf(status->message, sizeof status->message, "%s", message);
    png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}

struct MemoryReader {
    const uint8_t* data;
    std::size_t size;
    std::size_t position;
};

void ReadFromMemory(png_structp png, png_bytep out, png_size_t count) {
    auto* reader = static_cast<MemoryReader*>(png_get_io_ptr(png));
    if (count > reader->size - reader->position) png_error(png, "file is truncated");
    std::memcpy(out, reader->data + reader->position, count);
    reader->position += count;
}

void WriteToStream(png_structp png, png_bytep data, png_size_t count) {
    if (std::fwrite(data, 1, count, static_cast<std::FILE*>(png_get_io_ptr(png))) != count)
        png_error(png, "write failed");
}

void FlushNothing(png_structp) {}

// Decodes into `image` and `rows` (owned by the caller). False with status.message on error.
bool Decode(MemoryReader* reader, Image* image, std::vector<png_bytep>* rows, PngStatus* status) {
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, status, OnError, OnWarning);
    if (!png) {
        std::snprintf(status->message, sizeof status->message, "out of memory");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, nullptr, nullptr);
        std::snprintf(status->message, sizeof status->message, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, nullptr);
        return false;
    }
    png_set_user_limits(png, kMaxDimension, kMaxDimension);
    png_set_read_fn(png, reader, ReadFromMemory);
    png_read_info(png, info);

    png_uint_32 width = 0, height = 0;
    int bitDepth = 0, colorType = 0;
    png_get_IHDR(png, info, &width, &height, &bitDepth, &colorType, nullptr, nullptr, nullptr);
    if (colorType == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (colorType == PNG_COLOR_TYPE_GRAY && bitDepth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (colorType & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
    if (bitDepth == 16) png_set_swap(png);  // PNG is big-endian; holo runs on little-endian hosts
    png_set_interlace_handling(png);
    png_read_update_info(png, info);

    const int channels = png_get_channels(png, info);
    const int depth = png_get_bit_depth(png, info);
    if ((channels != 1 && channels != 3) || (depth != 8 && depth != 16))
        png_error(png, "unsupported sample layout");
    const uint64_t bytes = uint64_t(width) * height * channels * (depth / 8);
    if (bytes > kMaxBytes) png_error(png, "image too large");
    // Deflate expands at most 1032:1, so a header promising far more pixels than the file can
    // hold is refused before anything is allocated for them.
    if (bytes > 1100 * uint64_t(reader->size) + (1u << 20))
        png_error(png, "image size does not fit the file size");

    image->width = int(width), image->height = int(height), image->channels = channels,
    image->bitDepth = depth;
    rows->resize(height);
    const std::size_t rowSamples = std::size_t(width) * channels;
    if (depth == 8) {
        image->data8.assign(rowSamples * height, 0);
        for (png_uint_32 j = 0; j < height; ++j) (*rows)[j] = image->data8.data() + j * rowSamples;
    } else {
        image->data16.assign(rowSamples * height, 0);
        for (png_uint_32 j = 0; j < height; ++j)
            (*rows)[j] = reinterpret_cast<png_bytep>(image->data16.data() + j * rowSamples);
    }
    png_read_image(png, rows->data());
    png_read_end(png, nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
}

bool Encode(std::FILE* stream, const Image* image, const PngWriteOptions* options,
            std::vector<png_bytep>* rows, PngStatus* status) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, status, OnError, OnWarning);
    if (!png) {
        std::snprintf(status->message, sizeof status->message, "out of memory");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(status->message, sizeof status->message, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    static constexpr int kColorTypes[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                           PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
    png_set_write_fn(png, stream, WriteToStream, FlushNothing);
    png_set_IHDR(png, info, png_uint_32(image->width), png_uint_32(image->height), image->bitDepth,
                 kColorTypes[image->channels], PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, options->compressionLevel);
    if (options->runsOnly) png_set_compression_strategy(png, Z_RLE);
    if (!options->adaptiveFilter) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    if (options->srgbChunk) png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    if (image->bitDepth == 16) png_set_swap(png);
    png_write_image(png, rows->data());
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

// ---- The parallel encoder: 8-bit samples (the phase maps and the reconstructions), the rows
// filtered band by band where asked (FilterRows), the zlib stream cut into bands of rows that
// are compressed side by side. Each band is a raw
// deflate stream ended by a sync flush (byte-aligned, not final; the last band's ends the
// stream), so that the bands concatenated are one deflate stream; each becomes its own IDAT
// chunk (the PNG's IDAT chunks together hold the zlib stream), its CRC computed with it; the
// zlib header and the Adler-32 of the whole (the bands' combined, adler32_combine) are IDAT
// chunks of their own.

// Raw bytes a band aims at: big enough that the deflate state's set-up and the lost matches at
// the band's start cost nothing, small enough that a 1920 x 1080 grey map makes 8 bands.
constexpr std::size_t kBandBytes = std::size_t(1) << 18;

void PutBigEndian(std::vector<uint8_t>& out, uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(uint8_t(v >> shift));
}

// Completes the chunk whose `data` bytes lie at `slot` + 8: its length and type before them,
// the CRC-32 of type and data after; returns the chunk's size.
std::size_t FinishChunk(uint8_t* slot, const char* type, std::size_t data) {
    uint8_t* out = slot;
    for (int shift = 24; shift >= 0; shift -= 8) *out++ = uint8_t(data >> shift);
    std::memcpy(out, type, 4);
    const uint32_t crc = uint32_t(crc32(0L, slot + 4, uInt(data + 4)));
    out = slot + 8 + data;
    for (int shift = 24; shift >= 0; shift -= 8) *out++ = uint8_t(crc >> shift);
    return data + 12;
}

// A chunk (length, type, data, CRC-32 of type and data) appended to `out`.
void AppendChunk(std::vector<uint8_t>& out, const char* type, const uint8_t* data, std::size_t size) {
    const std::size_t start = out.size();
    out.resize(start + size + 12);
    if (size) std::memcpy(out.data() + start + 8, data, size);
    FinishChunk(out.data() + start, type, size);
}

// A band's slot in the image's output (one buffer on 2 MiB pages: on the 2-core VM each band's
// own fresh buffers cost a first touch of 16 us a 4 KiB page, a 1080p map's first write 8 ms
// where a later one took 2.3), and what was written there.
struct Band {
    std::size_t offset = 0, capacity = 0;  // the slot, in the output buffer
    std::size_t chunkBytes = 0;            // the IDAT chunk written at the slot's start, whole
    uLong adler = 1;                       // of the band's raw bytes
    std::size_t rawBytes = 0;
    bool ok = false;
};

// The room a band of `rawBytes` needs, stored or deflated: zlib's compressBound (which holds
// deflateBound's for holo's window and memory level, whatever the strategy), the sync flush's
// marker, the chunk's 12 bytes; at least the stored blocks' 5 bytes per 65535.
std::size_t BandCapacity(std::size_t rawBytes) {
    return std::max<std::size_t>(compressBound(uLong(rawBytes)) + 64, rawBytes + 5 * (rawBytes / 65535 + 1)) + 12;
}

// An 8-bit image's rows as the encoder reads them: interleaved samples in place (an Image), or
// separate planes, one per channel (PlanarImage8), interleaved row by row into a buffer.
class RowSource {
  public:
    explicit RowSource(const Image& image)
        : width_(image.width), height_(image.height), channels_(image.channels), samples_(image.data8.data()) {}
    explicit RowSource(const PlanarImage8& image)
        : width_(image.width), height_(image.height), channels_(int(image.planes.size())), planes_(&image.planes) {}
    int Width() const { return width_; }
    int Height() const { return height_; }
    int Channels() const { return channels_; }
    std::size_t RowBytes() const { return std::size_t(width_) * std::size_t(channels_); }
    // Row j's samples: where they lie, or interleaved into `scratch` (RowBytes() of them).
    const uint8_t* Row(int j, uint8_t* scratch) const {
        const std::size_t w = std::size_t(width_), start = w * std::size_t(j);
        if (samples_) return samples_ + RowBytes() * std::size_t(j);
        if (channels_ == 1) return (*planes_)[0].data() + start;
        for (int c = 0; c < channels_; ++c) {
            const uint8_t* plane = (*planes_)[std::size_t(c)].data() + start;
            for (std::size_t i = 0; i < w; ++i) scratch[i * std::size_t(channels_) + std::size_t(c)] = plane[i];
        }
        return scratch;
    }

  private:
    int width_, height_, channels_;
    const uint8_t* samples_ = nullptr;
    const std::vector<std::span<const uint8_t>>* planes_ = nullptr;
};

// The raw bytes of a band: rows [first, last) of the image, each row's filter byte (0: none)
// then its samples, or rows already filtered into a buffer (FilterRows).
class BandRows {
  public:
    BandRows(const RowSource& source, int first, int last, std::vector<uint8_t>& scratch)
        : source_(&source),
          rowBytes_(source.RowBytes()),
          first_(first),
          size_((rowBytes_ + 1) * std::size_t(last - first)),
          scratch_(&scratch) {
        scratch.resize(rowBytes_);
    }
    explicit BandRows(const std::vector<uint8_t>& filtered) : filtered_(filtered.data()), size_(filtered.size()) {}
    std::size_t Size() const { return size_; }
    // Copies the `n` raw bytes from `at` to `out`.
    void Copy(std::size_t at, std::size_t n, uint8_t* out) const {
        if (filtered_) {
            std::memcpy(out, filtered_ + at, n);
            return;
        }
        while (n > 0) {
            const std::size_t row = at / (rowBytes_ + 1), column = at % (rowBytes_ + 1);
            const std::size_t take = std::min(n, rowBytes_ + 1 - column);
            if (column == 0) {
                *out = 0;
                if (take > 1) std::memcpy(out + 1, Row(row), take - 1);
            } else {
                std::memcpy(out, Row(row) + (column - 1), take);
            }
            out += take;
            at += take;
            n -= take;
        }
    }

  private:
    const uint8_t* Row(std::size_t row) const { return source_->Row(first_ + int(row), scratch_->data()); }
    const RowSource* source_ = nullptr;
    const uint8_t* filtered_ = nullptr;
    std::size_t rowBytes_ = 0;
    int first_ = 0;
    std::size_t size_;
    std::vector<uint8_t>* scratch_ = nullptr;
};

// PNG's five row filters (the specification's section 9): each byte x of a row less a
// prediction from a, the byte `bpp` to its left, b, the byte above it (the previous row
// unfiltered; 0 on the first row), and c, above its left; 0 where a or c lies left of the row.
uint8_t Paeth(int a, int b, int c) {
    const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    return uint8_t(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// `above` is never null (the first row's is a row of zeros). One loop per filter, the first
// pixel's bytes (no left neighbour) apart, so that each loop vectorises.
void ApplyFilter(int type, const uint8_t* x, const uint8_t* above, std::size_t n, std::size_t bpp, uint8_t* out) {
    const std::size_t head = std::min(bpp, n);
    for (std::size_t i = 0; i < head; ++i) {
        const int b = above[i];
        out[i] = uint8_t(x[i] - (type == 2 ? b : type == 3 ? b / 2 : type == 4 ? Paeth(0, b, 0) : 0));
    }
    switch (type) {
        case 0: std::memcpy(out + head, x + head, n - head); break;
        case 1:
            for (std::size_t i = head; i < n; ++i) out[i] = uint8_t(x[i] - x[i - bpp]);
            break;
        case 2:
            for (std::size_t i = head; i < n; ++i) out[i] = uint8_t(x[i] - above[i]);
            break;
        case 3:
            for (std::size_t i = head; i < n; ++i) out[i] = uint8_t(x[i] - ((int(x[i - bpp]) + int(above[i])) >> 1));
            break;
        default:
            for (std::size_t i = head; i < n; ++i) out[i] = uint8_t(x[i] - Paeth(x[i - bpp], above[i], above[i - bpp]));
            break;
    }
}

// Rows [first, last) filtered row by row as libpng chooses by default: of the five filters the
// one whose filtered bytes, taken as signed, have the least sum of magnitudes (the first such
// in filter order on a tie); each row preceded by its filter's byte.
void FilterRows(const RowSource& source, int first, int last, std::vector<uint8_t>& filtered) {
    const std::size_t rowBytes = source.RowBytes(), bpp = std::size_t(source.Channels());
    filtered.resize((rowBytes + 1) * std::size_t(last - first));
    thread_local std::vector<uint8_t> trial, rowScratch, aboveScratch;
    trial.resize(rowBytes);
    rowScratch.resize(rowBytes);
    aboveScratch.assign(rowBytes, 0);
    const uint8_t* above = first > 0 ? source.Row(first - 1, aboveScratch.data()) : aboveScratch.data();
    for (int j = first; j < last; ++j) {
        const uint8_t* x = source.Row(j, rowScratch.data());
        uint8_t* out = filtered.data() + (rowBytes + 1) * std::size_t(j - first);
        uint64_t least = ~uint64_t(0);
        for (int type = 0; type < 5; ++type) {
            ApplyFilter(type, x, above, rowBytes, bpp, trial.data());
            uint64_t sum = 0;
            for (std::size_t i = 0; i < rowBytes; ++i) sum += trial[i] < 128 ? trial[i] : 256 - trial[i];
            if (sum < least) {
                least = sum;
                out[0] = uint8_t(type);
                std::memcpy(out + 1, trial.data(), rowBytes);
            }
        }
        // This row is the next one's above: where it was interleaved, keep it.
        if (x == rowScratch.data()) {
            std::swap(rowScratch, aboveScratch);
            above = aboveScratch.data();
        } else {
            above = x;
        }
    }
}

// `n` bytes deflated in one call as a raw stream (no zlib header) into `out`: ended where
// `final`, else closed by a sync flush (byte-aligned, so that the next band's stream follows
// on). The compressed size, or nothing where zlib failed or `capacity` was too small.
std::optional<std::size_t> DeflateRaw(const uint8_t* in, std::size_t n, int level, int strategy, bool final,
                                      uint8_t* out, std::size_t capacity) {
    z_stream zs{};
    if (deflateInit2(&zs, level, Z_DEFLATED, -15, 8, strategy) != Z_OK) return std::nullopt;
    zs.next_in = const_cast<Bytef*>(in);
    zs.avail_in = uInt(n);
    zs.next_out = out;
    zs.avail_out = uInt(capacity);
    const int result = deflate(&zs, final ? Z_FINISH : Z_SYNC_FLUSH);
    const bool done = final ? result == Z_STREAM_END : (result == Z_OK && zs.avail_in == 0 && zs.avail_out > 0);
    const std::size_t size = capacity - zs.avail_out;
    deflateEnd(&zs);
    if (!done) return std::nullopt;
    return size;
}

// Whether deflate at `level` gains enough on a band to be worth its time: kProbes slices of
// kProbeBytes spread over the band, deflated as one sample; a band whose sample shrinks by less
// than a 32nd is stored instead (StoreBand, at the speed of a copy). The phase maps of a lit
// scene are noise to deflate (level 1 made a 1080p map 0.04% larger than its rows, at 19 ms a
// map on 2 cores); their dark, flat parts compress, and keep being compressed.
constexpr std::size_t kProbes = 4;
constexpr std::size_t kProbeBytes = 4096;

bool WorthDeflating(const BandRows& rows, int level, int strategy) {
    if (level == 0 || rows.Size() < 4 * kProbes * kProbeBytes) return level != 0;
    std::vector<uint8_t> sample(kProbes * kProbeBytes);
    for (std::size_t p = 0; p < kProbes; ++p)
        rows.Copy(p * (rows.Size() - kProbeBytes) / (kProbes - 1), kProbeBytes,
                  sample.data() + p * kProbeBytes);
    std::vector<uint8_t> packed(BandCapacity(sample.size()));
    const std::optional<std::size_t> size =
        DeflateRaw(sample.data(), sample.size(), level, strategy, true, packed.data(), packed.size());
    return !size || *size < sample.size() - sample.size() / 32;
}

// The band as stored deflate blocks (RFC 1951 3.2.4), written straight into its IDAT chunk:
// each block of at most 65535 raw bytes a header byte (BFINAL on the image's last block, BTYPE
// 00; the band starts on a byte boundary, so its padding bits are that byte's), LEN and NLEN
// little-endian, the bytes. Stored blocks end on a byte boundary too, as a sync flush would.
void StoreBand(const BandRows& rows, bool final, uint8_t* slot, Band& band) {
    constexpr std::size_t kBlock = 65535;
    const std::size_t blocks = std::max<std::size_t>(1, (rows.Size() + kBlock - 1) / kBlock);
    const std::size_t data = rows.Size() + 5 * blocks;
    HOLO_CHECK(data + 12 <= band.capacity);
    uint8_t* out = slot + 8;
    for (std::size_t b = 0, at = 0; b < blocks; ++b) {
        const std::size_t n = std::min(kBlock, rows.Size() - at);
        *out++ = final && b + 1 == blocks ? 1 : 0;
        *out++ = uint8_t(n);
        *out++ = uint8_t(n >> 8);
        *out++ = uint8_t(~n);
        *out++ = uint8_t(~n >> 8);
        rows.Copy(at, n, out);
        band.adler = adler32(band.adler, out, uInt(n));  // of the copy: each row read once
        out += n;
        at += n;
    }
    band.chunkBytes = FinishChunk(slot, "IDAT", data);
    band.ok = true;
}

// Rows [first, last), deflated as described above, or stored where deflate gains too little.
// The band's bytes go into `slot` (band.capacity of them). Its work buffers are its thread's,
// kept from band to band, so that a band touches no fresh memory but its slot.
void EncodeBand(const RowSource& source, int first, int last, bool final, int level, int strategy, bool adaptive,
                uint8_t* slot, Band& band) {
    thread_local std::vector<uint8_t> filtered, raw, scratch;
    if (adaptive) FilterRows(source, first, last, filtered);
    const BandRows rows = adaptive ? BandRows(filtered) : BandRows(source, first, last, scratch);
    band.rawBytes = rows.Size();
    band.adler = adler32(0L, Z_NULL, 0);
    if (!WorthDeflating(rows, level, strategy)) return StoreBand(rows, final, slot, band);
    const uint8_t* input = filtered.data();
    if (!adaptive) {
        raw.resize(rows.Size());
        rows.Copy(0, raw.size(), raw.data());
        input = raw.data();
    }
    band.adler = adler32(band.adler, input, uInt(rows.Size()));
    const std::optional<std::size_t> size =
        DeflateRaw(input, rows.Size(), level, strategy, final, slot + 8, band.capacity - 12);
    if (!size) return;
    band.chunkBytes = FinishChunk(slot, "IDAT", *size);
    band.ok = true;
}

// Whether the parallel encoder writes this image (else libpng does, one thread).
bool LargeEnoughForBands(std::size_t rowBytes, int height) {
    return (rowBytes + 1) * std::size_t(height) >= 2 * kBandBytes;
}

// The chunks png_set_sRGB_gAMA_and_cHRM has libpng write: sRGB (perceptual intent), gAMA
// 1/2.2 and cHRM the sRGB primaries and D65 white, each times 100000.
void AppendSrgbChunks(std::vector<uint8_t>& out) {
    const uint8_t intent = 0;
    AppendChunk(out, "sRGB", &intent, 1);
    std::vector<uint8_t> data;
    PutBigEndian(data, 45455);
    AppendChunk(out, "gAMA", data.data(), data.size());
    data.clear();
    for (uint32_t v : {31270u, 32900u, 64000u, 33000u, 30000u, 60000u, 15000u, 6000u}) PutBigEndian(data, v);
    AppendChunk(out, "cHRM", data.data(), data.size());
}

// False with status.message on a failed write or deflate.
bool EncodeInBands(std::FILE* stream, const RowSource& image, const PngWriteOptions& options, PngStatus* status) {
    const int level = options.compressionLevel, strategy = options.runsOnly ? Z_RLE : Z_DEFAULT_STRATEGY;
    const std::size_t rowBytes = image.RowBytes();
    const int height = image.Height();
    const int rowsPerBand = int(std::max<std::size_t>(1, kBandBytes / (rowBytes + 1)));
    const int bands = (height + rowsPerBand - 1) / rowsPerBand;
    std::vector<Band> encoded(static_cast<std::size_t>(bands));
    std::size_t total = 0;
    for (int b = 0; b < bands; ++b) {
        const int first = b * rowsPerBand, last = std::min(height, first + rowsPerBand);
        Band& band = encoded[std::size_t(b)];
        band.offset = total;
        band.capacity = BandCapacity((rowBytes + 1) * std::size_t(last - first));
        total += band.capacity;
    }
    AlignedVector<uint8_t> output;
    ResizeOnHugePages(output, total);
    tbb::parallel_for(0, bands, [&](int b) {
        const int first = b * rowsPerBand, last = std::min(height, first + rowsPerBand);
        Band& band = encoded[std::size_t(b)];
        EncodeBand(image, first, last, b + 1 == bands, level, strategy, options.adaptiveFilter,
                   output.data() + band.offset, band);
    });
    uLong adler = encoded[0].adler;
    for (std::size_t b = 0; b < encoded.size(); ++b) {
        if (!encoded[b].ok) {
            std::snprintf(status->message, sizeof status->message, "deflate failed");
            return false;
        }
        if (b > 0) adler = adler32_combine(adler, encoded[b].adler, z_off_t(encoded[b].rawBytes));
    }
    static constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    static constexpr uint8_t kColorTypes[5] = {0, 0, 4, 2, 6};  // grey, grey+alpha, RGB, RGBA
    std::vector<uint8_t> head(kSignature, kSignature + 8);
    std::vector<uint8_t> ihdr;
    PutBigEndian(ihdr, uint32_t(image.Width()));
    PutBigEndian(ihdr, uint32_t(height));
    ihdr.insert(ihdr.end(), {uint8_t(8), kColorTypes[image.Channels()], 0, 0, 0});
    AppendChunk(head, "IHDR", ihdr.data(), ihdr.size());
    if (options.srgbChunk) AppendSrgbChunks(head);
    // Deflate with a 32 KiB window, FLEVEL saying how hard it tried (RFC 1950), and FCHECK
    // making the two bytes a multiple of 31.
    const unsigned flevel = level < 2 ? 0 : level < 6 ? 1 : level == 6 ? 2 : 3;
    const unsigned cmfFlg = 0x78u << 8 | flevel << 6;
    const uint8_t zlibHeader[2] = {0x78, uint8_t((cmfFlg + (31 - cmfFlg % 31) % 31) & 0xff)};
    AppendChunk(head, "IDAT", zlibHeader, 2);
    std::vector<uint8_t> tail, trailer;
    PutBigEndian(trailer, uint32_t(adler));
    AppendChunk(tail, "IDAT", trailer.data(), trailer.size());
    AppendChunk(tail, "IEND", nullptr, 0);
    bool written = std::fwrite(head.data(), 1, head.size(), stream) == head.size();
    for (const Band& band : encoded)
        written = written && std::fwrite(output.data() + band.offset, 1, band.chunkBytes, stream) == band.chunkBytes;
    written = written && std::fwrite(tail.data(), 1, tail.size(), stream) == tail.size();
    if (!written) std::snprintf(status->message, sizeof status->message, "write failed");
    return written;
}

}  // namespace

namespace {

void CheckWritable(const std::string& path, int width, int height, const PngWriteOptions& options) {
    HOLO_CHECK(options.compressionLevel >= 0 && options.compressionLevel <= 9);
    if (width < 1 || height < 1 || uint32_t(width) > kMaxDimension || uint32_t(height) > kMaxDimension)
        ThrowInput("{}: cannot write a {} x {} PNG", UserPath(path), width, height);
}

void WriteInBands(const std::string& path, const RowSource& rows, const PngWriteOptions& options) {
    AtomicFile file(path);
    PngStatus status;
    if (!EncodeInBands(file.Stream(), rows, options, &status))
        ThrowInput("{}: cannot write PNG ({})", UserPath(path), status.message);
    file.Commit();
}

}  // namespace

void WritePng(const std::string& path, const Image& image, const PngWriteOptions& options) {
    HOLO_CHECK(image.channels >= 1 && image.channels <= 4);
    HOLO_CHECK(image.bitDepth == 8 || image.bitDepth == 16);
    HOLO_CHECK((image.bitDepth == 8 ? image.data8.size() : image.data16.size()) == image.SampleCount());
    CheckWritable(path, image.width, image.height, options);
    if (image.bitDepth == 8 && LargeEnoughForBands(std::size_t(image.width) * std::size_t(image.channels), image.height))
        return WriteInBands(path, RowSource(image), options);

    AtomicFile file(path);
    PngStatus status;
    std::vector<png_bytep> rows(image.height);
    const std::size_t rowSamples = std::size_t(image.width) * image.channels;
    for (int j = 0; j < image.height; ++j)
        rows[j] = image.bitDepth == 8
                      ? const_cast<png_bytep>(image.data8.data() + j * rowSamples)
                      : reinterpret_cast<png_bytep>(const_cast<uint16_t*>(image.data16.data() + j * rowSamples));
    if (!Encode(file.Stream(), &image, &options, &rows, &status))
        ThrowInput("{}: cannot write PNG ({})", UserPath(path), status.message);
    file.Commit();
}

void WritePng(const std::string& path, const PlanarImage8& image, const PngWriteOptions& options) {
    HOLO_CHECK(!image.planes.empty() && image.planes.size() <= 4);
    for (const std::span<const uint8_t>& plane : image.planes)
        HOLO_CHECK(plane.size() == std::size_t(std::max(image.width, 0)) * std::size_t(std::max(image.height, 0)));
    CheckWritable(path, image.width, image.height, options);
    const int channels = int(image.planes.size());
    if (LargeEnoughForBands(std::size_t(image.width) * std::size_t(channels), image.height))
        return WriteInBands(path, RowSource(image), options);
    // Small: interleaved into an Image for libpng.
    Image interleaved(image.width, image.height, channels, 8);
    const RowSource rows(image);
    for (int j = 0; j < image.height; ++j) {
        uint8_t* row = interleaved.data8.data() + rows.RowBytes() * std::size_t(j);
        const uint8_t* samples = rows.Row(j, row);
        if (samples != row) std::memcpy(row, samples, rows.RowBytes());
    }
    WritePng(path, interleaved, options);
}

Image ReadPng(const std::string& path) {
    std::vector<uint8_t> bytes = ReadFileBytes(path);
    if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0)
        ThrowInput("{}: not a PNG file (bad signature)", path);
    MemoryReader reader{bytes.data(), bytes.size(), 0};
    Image image;
    std::vector<png_bytep> rows;
    PngStatus status;
    if (!Decode(&reader, &image, &rows, &status)) ThrowInput("{}: bad PNG file ({})", path, status.message);
    return image;
}

}  // namespace holo
