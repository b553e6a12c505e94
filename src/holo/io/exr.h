// OpenEXR files: single-part scanline files with HALF or FLOAT channels, uncompressed or ZIP
// (zlib), written by the OpenEXR library, so that linear reconstructions open in image tools
// (DESIGN.md "Reconstruction and metrics"). The reader, holo's own and bounds-checked against
// the bytes read (docs/robustness.md), takes what the writer makes and
// the other simple scanline files: NONE, RLE, ZIPS and ZIP compression, HALF, FLOAT and UINT
// channels, any data window; tiled, deep and multi-part files are refused.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "holo/util/aligned.h"

namespace holo {

enum class ExrPixelType { Uint = 0, Half = 1, Float = 2 };
enum class ExrCompression { None = 0, Rle = 1, Zips = 2, Zip = 3 };

struct ExrWriteOptions {
    ExrPixelType pixelType = ExrPixelType::Float;      // Half or Float
    ExrCompression compression = ExrCompression::Zip;  // None, Zips or Zip
};

struct ExrChannel {
    std::string name;  // "R", "G", "B", "Y", ...
    const RealPlane* plane;
};

// Writes the channels (all of one size; stored in name order, as EXR requires) atomically.
// Throws InputError naming the file when it cannot be written.
void WriteExr(const std::string& path, std::span<const ExrChannel> channels,
              const ExrWriteOptions& options = {});
void WriteExrRgb(const std::string& path, const RealPlane& r, const RealPlane& g, const RealPlane& b,
                 const ExrWriteOptions& options = {});

struct ExrImage {
    int width = 0;
    int height = 0;
    ExrCompression compression = ExrCompression::None;
    std::vector<std::string> names;  // in file order (sorted)
    std::vector<ExrPixelType> types;
    std::vector<RealPlane> planes;

    const RealPlane* Find(std::string_view name) const;  // nullptr when absent
};

// Throws InputError naming the file and the attribute or scanline block at fault.
ExrImage ReadExr(const std::string& path);

// IEEE 754 binary16 conversions (round to nearest even; overflow to infinity; NaN kept).
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t half);

}  // namespace holo
