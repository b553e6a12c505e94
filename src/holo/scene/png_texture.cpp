#include "holo/scene/png_texture.h"

#include <png.h>

#include <fmt/format.h>

#include <cstdint>
#include <cstring>
#include <filesystem>

#include "holo/util/limits.h"

namespace holo {
namespace {

bool FinishRead(png_image& image, std::size_t fileSize, Texture& texture, std::string& error) {
    if (PNG_IMAGE_FAILED(image)) {
        error = image.message;
        png_image_free(&image);
        return false;
    }
    image.format = PNG_FORMAT_RGB;  // grey, palette and alpha are converted; alpha is dropped
    // Checked before the buffer is allocated: deflate expands at most 1032:1 and a 1-bit palette
    // pixel becomes 24 bits of RGB, so a header claiming more cannot be honest (a ~100-byte file
    // declaring 37837 x 37837 pixels would otherwise cost 4 GB).
    const uint64_t decoded = uint64_t(image.width) * image.height * 3;
    if (decoded > kMaxDeflateRatio * 24 * uint64_t(fileSize) + (uint64_t(1) << 20) || image.width > (1u << 16) ||
        image.height > (1u << 16)) {
        error = fmt::format("{} x {} pixels declared in a {}-byte file", image.width, image.height, fileSize);
        png_image_free(&image);
        return false;
    }
    texture.width = int(image.width);
    texture.height = int(image.height);
    texture.srgb.assign(PNG_IMAGE_SIZE(image), 0);
    if (!png_image_finish_read(&image, nullptr, texture.srgb.data(), 0, nullptr)) {
        error = image.message;
        png_image_free(&image);
        return false;
    }
    if (texture.width <= 0 || texture.height <= 0) {
        error = "empty image";
        return false;
    }
    return true;
}

}  // namespace

bool DecodePngFile(const std::string& path, Texture& texture, std::string& error) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    std::error_code ec;
    std::size_t fileSize = std::size_t(std::filesystem::file_size(path, ec));
    if (ec) {
        error = ec.message();
        return false;
    }
    png_image_begin_read_from_file(&image, path.c_str());
    return FinishRead(image, fileSize, texture, error);
}

bool DecodePngMemory(const void* data, std::size_t size, Texture& texture, std::string& error) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    png_image_begin_read_from_memory(&image, data, size);
    return FinishRead(image, size, texture, error);
}

}  // namespace holo
