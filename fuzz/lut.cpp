// Phase look-up tables (encode/lut.h).
#include "fuzz/fuzz_input.h"
#include "holo/encode/lut.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".lut", [](const std::string& path) { holo::Lut::FromFile(path); });
}
