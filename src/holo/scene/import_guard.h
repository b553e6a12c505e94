// A guard around a third-party scene import (assimp, docs/robustness.md "The guard in front of
// assimp"). Formats holo pre-parses (PLY) are refused before the import when they are
// malformed; for the others a crash inside the importer (SIGSEGV, SIGBUS, SIGFPE, SIGILL,
// SIGABRT) or an import that runs past its time limit would take the process down or hang it.
// While a GuardedImport lives, either ends the process with one line naming the file and exit
// status 2, after removing the run's registered partial outputs (io/cleanup.h), instead of a
// core dump or a hang. The guard is off until the executable enables it: a host that embeds
// the library keeps its own signal handlers.
#pragma once

#include <string>

namespace holo {

// Turns the guard on for this process (holo's main does), with a time limit per import in
// whole seconds (0: none). The limit is $HOLO_IMPORT_SECONDS when set, else `seconds`.
void EnableImportGuard(unsigned seconds);

class GuardedImport {
  public:
    // `file`: the scene file, as the message names it. Guards the calling thread's work until
    // destroyed (imports are not nested). For the guard's tests, $HOLO_TEST_IMPORT_FAULT =
    // "crash" or "hang" makes a guarded import crash or hang here.
    explicit GuardedImport(const std::string& file);
    ~GuardedImport();
    GuardedImport(const GuardedImport&) = delete;
    GuardedImport& operator=(const GuardedImport&) = delete;

  private:
    bool active_ = false;
};

}  // namespace holo
