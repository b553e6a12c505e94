// PNG files through holo's reader (io/png.h), header checks included.
#include "fuzz/fuzz_input.h"
#include "holo/io/png.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".png", [](const std::string& path) { holo::ReadPng(path); });
}
