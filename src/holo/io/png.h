// PNG: holo's phase maps (8-bit grey and packed RGB, DESIGN.md "Encoding and output"), sRGB
// reconstructions, and users' reference images. Read through libpng; written by holo's own
// encoder on every core where the image is 8-bit and large (docs/formats.md "PNG"), else by
// libpng.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "holo/io/image.h"

namespace holo {

struct PngWriteOptions {
    int compressionLevel = 6;    // zlib 0..9
    bool adaptiveFilter = true;  // each row's filter chosen as libpng chooses; false: no filter
                                 // (faster for phase maps, which are noise-like)
    bool srgbChunk = false;      // tag the file as sRGB (for reconstructions, never for phase maps)
    bool runsOnly = false;       // deflate looks for runs of one byte only (zlib's Z_RLE): the phase
                                 // maps' one redundancy (the level of a zero field), at half the time
};

// Writes 8- or 16-bit grey (1 channel), grey+alpha (2), RGB (3) or RGBA (4) samples exactly
// as stored, atomically (io/file.h). Throws InputError naming the file on failure.
void WritePng(const std::string& path, const Image& image, const PngWriteOptions& options = {});

// 8-bit samples held as separate planes, one per channel (1: grey, 2: grey+alpha, 3: RGB, 4:
// RGBA), each width x height row-major: a phase map's levels, or the three channels' maps that
// the packed RGB file holds, written without first interleaving them into an Image.
struct PlanarImage8 {
    int width = 0, height = 0;
    std::vector<std::span<const uint8_t>> planes;
};

// The same file as WritePng of the interleaved Image, byte for byte.
void WritePng(const std::string& path, const PlanarImage8& image, const PngWriteOptions& options = {});

// Reads a PNG as grey (1 channel) or RGB (3) at 8 or 16 bits, samples exactly as stored (no
// gamma or colour conversion): palette images become RGB, 1/2/4-bit grey becomes 8-bit, an
// alpha channel or tRNS transparency is dropped (not composited). Throws InputError naming the
// file on a missing, truncated or corrupt file, or one larger than 65536 x 65536 or 4 GiB.
Image ReadPng(const std::string& path);

}  // namespace holo
