// Errors, in two kinds (STYLE.md "Errors"):
//  - InputError: bad user input (a file, a key, a value). The message names it; the CLI prints
//    it on one line and exits with status 2.
//  - HOLO_CHECK: a broken invariant inside holo, a bug. Throws InternalError.
// Library code throws; only the executable decides to exit.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace holo {

class InputError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

class InternalError : public std::logic_error {
  public:
    using std::logic_error::logic_error;
};

// Throws InputError with a formatted message: InputErrorf("{}: no such file", path).
template <typename... Args>
[[noreturn]] void ThrowInput(fmt::format_string<Args...> format, Args&&... args) {
    throw InputError(fmt::format(format, std::forward<Args>(args)...));
}

[[noreturn]] void ThrowInternal(const char* file, int line, const std::string& what);

// An environment variable that forces a choice either way: "1" true, "0" false; unset or
// empty: `unset`. Any other value: InputError naming it, and what unset means (`unsetMeaning`).
bool EnvironmentChoice(const char* name, bool unset, const char* unsetMeaning);

}  // namespace holo

#define HOLO_CHECK(cond)                                                         \
    do {                                                                         \
        if (!(cond)) ::holo::ThrowInternal(__FILE__, __LINE__, "check failed: " #cond); \
    } while (0)

#define HOLO_CHECK_MSG(cond, msg)                                                          \
    do {                                                                                   \
        if (!(cond)) ::holo::ThrowInternal(__FILE__, __LINE__, std::string("check failed: " #cond ": ") + (msg)); \
    } while (0)
