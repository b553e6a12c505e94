// A directory of outputs written all or nothing: files go to a hidden staging folder inside
// the target directory and are moved into place by Commit(); when the run fails first, the
// staging folder is removed and the directory holds nothing new. The folders it had to
// create for the target are removed too, so a failed `render --out DIR` leaves no DIR. On
// SIGINT or SIGTERM the executable's handler does the same (io/cleanup.h); a staging folder
// left by a killed process is removed by the next StagedDirectory on that directory.
#pragma once

#include <string>
#include <vector>

namespace holo {

class StagedDirectory {
  public:
    // Creates `directory` (and parents) when `create`; otherwise it must exist (InputError).
    explicit StagedDirectory(std::string directory, bool create = true);
    ~StagedDirectory();  // removes the staging folder, and the folders it created, if not committed
    StagedDirectory(const StagedDirectory&) = delete;
    StagedDirectory& operator=(const StagedDirectory&) = delete;

    // Path to write `name` to (inside the staging folder); remembered for Commit().
    std::string File(const std::string& name);
    void Commit();
    const std::string& Directory() const { return directory_; }

  private:
    std::string directory_;
    std::string staging_;
    std::vector<std::string> names_;
    std::vector<std::string> created_;  // folders this run created, outermost first
    bool committed_ = false;
};

}  // namespace holo
