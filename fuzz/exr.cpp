// OpenEXR files through holo's reader (io/exr.h).
#include "fuzz/fuzz_input.h"
#include "holo/io/exr.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".exr", [](const std::string& path) { holo::ReadExr(path); });
}
