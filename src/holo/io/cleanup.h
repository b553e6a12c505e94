// Partial outputs that a signal must not leave behind. AtomicFile's temporaries and
// StagedDirectory's staging folders (and the output folders it created) register here while
// they exist; on SIGINT, SIGTERM or SIGHUP the handler installed by the executable removes
// them and the process then dies of the signal as it would have. SIGKILL cannot be caught:
// StagedDirectory removes a dead process's staging folder on the next run into the same
// directory instead.
#pragma once

#include <string>

namespace holo {

// File: unlinked. Staging: a folder only holo wrote into, emptied (subfolders too) and
// removed. Created: a folder this run made for its outputs, removed only when empty.
enum class PartialKind { File, Staging, Created };

// Remembers `path` for removal on a signal (best effort: a fixed table of 512 entries, so that
// the handler needs no allocation or lock; past that, registration is skipped). Thread-safe.
void RegisterPartial(const std::string& path, PartialKind kind);
// Forgets `path` (committed or already removed).
void UnregisterPartial(const std::string& path);

// Installs the handlers for SIGINT, SIGTERM and SIGHUP; only the executable calls this.
void InstallPartialCleanupOnSignals();

// What the handler does, callable from a test: unlinks every registered file, empties and
// removes every staging folder, then removes every created folder that is left empty, the
// last registered first.
void RemoveRegisteredPartials() noexcept;

// The name a user gave for a path inside a staging folder: "DIR/.holo-partial-PID/NAME" (and
// an AtomicFile temporary ".NAME.tmp-..." beside it) reads "DIR/NAME"; other paths unchanged.
std::string UserPath(const std::string& path);

}  // namespace holo
