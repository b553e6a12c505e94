#include "holo/util/error.h"

#include <cstdlib>

namespace holo {

void ThrowInternal(const char* file, int line, const std::string& what) {
    throw InternalError(fmt::format("internal error at {}:{}: {}", file, line, what));
}

bool EnvironmentChoice(const char* name, bool unset, const char* unsetMeaning) {
    const char* value = std::getenv(name);
    const std::string choice = value ? value : "";
    if (choice.empty()) return unset;
    if (choice != "0" && choice != "1")
        ThrowInput("{} = \"{}\": expected 1 or 0 (or unset: {})", name, choice, unsetMeaning);
    return choice == "1";
}

}  // namespace holo
