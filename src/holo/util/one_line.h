// A message or a name on one line: holo's errors are one line (DESIGN.md), and text from a
// library or a file name may hold line breaks.
#pragma once

#include <string>

namespace holo {

// `text` with every '\n' and '\r' turned into a space.
inline std::string OneLine(std::string text) {
    for (char& c : text)
        if (c == '\n' || c == '\r') c = ' ';
    return text;
}

}  // namespace holo
