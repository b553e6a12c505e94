// A render folder as `holo reconstruct` scans it: the input's lines up to a line "---" are file
// names (created empty; names with '/' are skipped), the rest is the folder's holo.toml.
#include <filesystem>

#include "fuzz/fuzz_input.h"
#include "holo/core/options.h"
#include "holo/io/phase_maps.h"
#include "holo/util/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    namespace fs = std::filesystem;
    const fs::path folder = holo::fuzz::Folder() / "run";
    std::error_code ec;
    fs::remove_all(folder, ec);
    fs::create_directory(folder);
    std::string_view text = holo::fuzz::Text(data, size);
    while (!text.empty()) {
        const std::size_t end = std::min(text.find('\n'), text.size());
        const std::string_view name = text.substr(0, end);
        text.remove_prefix(std::min(end + 1, text.size()));
        if (name == "---") break;
        if (name.empty() || name == "." || name == ".." || name.size() > 200 ||
            name.find_first_of(std::string_view("/\0", 2)) != std::string_view::npos)
            continue;
        holo::fuzz::WriteInput({}, "run/" + std::string(name));
    }
    holo::fuzz::WriteInput(text, "run/holo.toml");
    return holo::fuzz::Run([&] {
        holo::FindPhaseMaps(folder.string());
        holo::Config config = holo::Config::FromFile((folder / "holo.toml").string());
        holo::ParseRunOptions(config);
    });
}
