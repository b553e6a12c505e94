// JSON as holo reads it back (channel_power.json, the batch manifest, MPI messages): strict
// parsing, and what it prints parses again to the same text.
#include "fuzz/fuzz_input.h"
#include "holo/util/json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::Run([&] {
        const holo::Json doc = holo::Json::Parse(std::string(holo::fuzz::Text(data, size)), "fuzz.json");
        const std::string text = doc.Dump(0);
        if (holo::Json::Parse(text, "printed").Dump(0) != text) {
            std::fprintf(stderr, "holo fuzz: printed JSON does not read back the same\n");
            std::abort();
        }
    });
}
