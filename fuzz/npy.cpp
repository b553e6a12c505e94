// NumPy .npy arrays (io/npy.h).
#include "fuzz/fuzz_input.h"
#include "holo/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".npy", [](const std::string& path) { holo::ReadNpy(path); });
}
