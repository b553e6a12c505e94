// A TOML configuration: parsed, every key read into the run's options, unknown keys refused.
#include "fuzz/fuzz_input.h"
#include "holo/core/options.h"
#include "holo/util/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::Run([&] {
        holo::Config config = holo::Config::FromString(holo::fuzz::Text(data, size), "fuzz.toml");
        holo::ParseRunOptions(config);
        config.CheckAllRead();
    });
}
