#include "holo/io/phase_maps.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <regex>
#include <utility>

#include "holo/io/file.h"
#include "holo/util/error.h"

namespace holo {

namespace fs = std::filesystem;

std::array<std::vector<std::string>, kChannels> FindPhaseMaps(const std::string& directory) {
    if (!fs::is_directory(directory)) ThrowInput("{}: no such directory", directory);
    std::array<std::vector<std::pair<int, std::string>>, kChannels> found;
    const std::regex pattern("phase_([rgb])_([0-9]+)\\.png");
    for (const auto& entry : fs::directory_iterator(directory)) {
        std::smatch match;
        std::string name = entry.path().filename().string();
        if (!std::regex_match(name, match, pattern)) continue;
        int channel = match[1] == "r" ? 0 : match[1] == "g" ? 1 : 2;
        // A number beyond int is a file holo did not write (render.frames <= 100000).
        int frame = 0;
        std::string digits = match[2];
        auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), frame);
        if (error != std::errc() || end != digits.data() + digits.size())
            ThrowInput("{}: frame number {} in the file name is out of range", entry.path().string(),
                       Printable(digits));
        found[channel].emplace_back(frame, entry.path().string());
    }
    std::array<std::vector<std::string>, kChannels> paths;
    for (int c = 0; c < kChannels; ++c) {
        std::sort(found[c].begin(), found[c].end());
        for (auto& [frame, path] : found[c]) paths[c].push_back(path);
    }
    if (paths[0].empty() && paths[1].empty() && paths[2].empty())
        ThrowInput("{}: no phase maps (phase_r_000.png, phase_g_000.png, ...)", directory);
    return paths;
}

}  // namespace holo
