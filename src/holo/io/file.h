// Files holo writes and reads. Every output goes through AtomicFile: the bytes go to a
// temporary file in the destination's directory, which is renamed over the destination only
// once everything is written, so a failed run leaves no partial file (DESIGN.md
// "Command-line contract"). Readers load the whole file with ReadFileBytes and parse from
// memory with bounds checks, so a truncated or hostile file is an InputError, never a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace holo {

class AtomicFile {
  public:
    // Creates "<dir>/.<name>.tmp-<unique>" beside `path`; throws InputError naming `path`
    // when the directory is missing or not writable.
    explicit AtomicFile(std::string path);
    ~AtomicFile();  // Not committed: closes and removes the temporary file.
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    // Appends bytes; throws InputError naming the destination on a write error (disk full).
    void Write(const void* data, std::size_t size);
    void Write(std::string_view text) { Write(text.data(), text.size()); }
    // The stream, for libraries that write through a FILE*. Errors are caught by Commit().
    std::FILE* Stream() { return stream_; }

    // Flushes, closes and renames the temporary file onto the destination (no fsync: holo's
    // outputs are reproducible, a crash of the machine may lose them but never leaves a
    // partial file under the final name). Throws InputError on failure; the temporary is
    // removed either way.
    void Commit();

    const std::string& Path() const { return path_; }
    const std::string& TempPath() const { return tempPath_; }

  private:
    void Discard() noexcept;

    std::string path_;
    std::string tempPath_;
    std::FILE* stream_ = nullptr;
    bool committed_ = false;
};

// Runs `writer` on an AtomicFile for `path` and commits it. If `writer` throws, the
// temporary file is removed and the exception propagates; an existing file at `path` is left
// as it was.
void WriteFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& writer);

// Creates `directory` and its parents (like mkdir -p) for output files; throws InputError
// naming it when that fails or when it exists and is not a directory.
void CreateOutputDirectory(const std::string& directory);

// The whole content of a file. Throws InputError "PATH: no such file", "PATH: is a
// directory", "PATH: is a device, not a file", "PATH: cannot read (reason)" or, past
// `maxBytes` (256 MiB at most for a pipe), "PATH: file too large".
std::vector<uint8_t> ReadFileBytes(const std::string& path, std::size_t maxBytes = std::size_t(1) << 34);

// Text from a file, made safe for a one-line message: control and non-ASCII bytes become
// '?', and it is cut to `maxLength` characters ("..." added).
std::string Printable(std::string_view text, std::size_t maxLength = 60);

}  // namespace holo
