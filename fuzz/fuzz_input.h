// The libFuzzer targets' common part (docs/robustness.md "Fuzzing"). Each target hands one
// input to one of holo's parsers; a refusal (InputError) is an expected outcome, and any other
// exception is a finding: the target aborts, so that libFuzzer saves the input as a crash.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "holo/util/error.h"

namespace holo::fuzz {

// This process's own folder, removed at a normal exit: under HOLO_FUZZ_TMPDIR when set
// (scripts/fuzz.sh sets one and removes it, as a crash or timeout skips the removal), else in
// /dev/shm when there is one (rewriting a file on ext4 flushes it: 200 inputs a second instead
// of thousands), else under TMPDIR or /tmp.
inline const std::filesystem::path& Folder() {
    static const std::filesystem::path folder = [] {
        const char* own = std::getenv("HOLO_FUZZ_TMPDIR");
        const char* tmp = std::getenv("TMPDIR");
        std::string base = own && *own                        ? own
                           : ::access("/dev/shm", W_OK) == 0 ? "/dev/shm"
                           : tmp && *tmp                      ? tmp
                                                              : "/tmp";
        std::string pattern = base + "/holo-fuzz-XXXXXX";
        if (!::mkdtemp(pattern.data())) {
            std::perror("holo fuzz: mkdtemp");
            std::abort();
        }
        std::atexit([] { std::error_code ec; std::filesystem::remove_all(Folder(), ec); });
        return std::filesystem::path(pattern);
    }();
    return folder;
}

// Writes the input to FOLDER/NAME and returns the path (the parsers read files).
inline std::string WriteInput(std::string_view bytes, const std::string& name) {
    const std::string path = (Folder() / name).string();
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
    return path;
}

inline std::string_view Text(const uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

// Runs `parse`: returns normally when it accepts or refuses the input with InputError.
template <typename Parse>
int Run(Parse&& parse) {
    try {
        parse();
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "holo fuzz: not an InputError: %s\n", e.what());
        std::abort();
    }
    return 0;
}

// A target that parses the file FOLDER/input<EXTENSION> with `parse(path)`.
template <typename Parse>
int RunOnFile(const uint8_t* data, std::size_t size, const char* extension, Parse&& parse) {
    const std::string path = WriteInput(Text(data, size), std::string("input") + extension);
    return Run([&] { parse(path); });
}

}  // namespace holo::fuzz
