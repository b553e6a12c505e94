// The phase maps of a render folder (DESIGN.md "Command-line contract"): the files named
// phase_{r,g,b}_NNN.png that `holo render` writes, found by name.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "holo/core/slm.h"

namespace holo {

// The paths of DIR's phase_{r,g,b}_NNN.png by channel, sorted by frame number; other names are
// left alone. Throws InputError naming the folder when it is missing or holds no phase map, and
// the file when its frame number does not fit an int.
std::array<std::vector<std::string>, kChannels> FindPhaseMaps(const std::string& directory);

}  // namespace holo
