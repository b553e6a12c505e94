// `--set KEY=VALUE` assignments, one per line, then the run's options from them.
#include "fuzz/fuzz_input.h"
#include "holo/core/options.h"
#include "holo/util/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::Run([&] {
        holo::Config config;
        std::string_view text = holo::fuzz::Text(data, size);
        while (!text.empty()) {
            const std::size_t end = std::min(text.find('\n'), text.size());
            config.Set(text.substr(0, end));
            text.remove_prefix(std::min(end + 1, text.size()));
        }
        holo::ParseRunOptions(config);
        config.CheckAllRead();
    });
}
