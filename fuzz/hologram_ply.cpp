// Hologram point files (io/hologram_ply.h), as `holo points` reads them.
#include "fuzz/fuzz_input.h"
#include "holo/io/hologram_ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".ply",
                                 [](const std::string& path) { holo::ReadHologramPly(path, 0.01); });
}
