// Named per-stage timers and counters (STYLE.md "Measure inside"): each stage adds its time
// and counts (points scattered, rays cast, segments culled, fragments splatted); the CLI
// prints them with --stats and writes them to timings.json.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>

namespace holo {

struct Stats {
    std::map<std::string, double> milliseconds;  // stage -> accumulated ms
    std::map<std::string, int64_t> counters;     // name -> count
    std::map<std::string, std::string> labels;   // name -> text (e.g. "device": the GPU's name)

    void AddTime(const std::string& stage, double ms) { milliseconds[stage] += ms; }
    void Count(const std::string& name, int64_t n) { counters[name] += n; }
    void Merge(const Stats& other);
    std::string Table() const;  // human-readable summary
};

// Adds the scope's wall time to stats.milliseconds[stage] (when stats is not null).
class ScopedTimer {
  public:
    ScopedTimer(Stats* stats, std::string stage)
        : stats_(stats), stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}
    ~ScopedTimer() { Stop(); }
    double Stop() {
        if (stopped_) return elapsed_;
        stopped_ = true;
        elapsed_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
        if (stats_) stats_->AddTime(stage_, elapsed_);
        return elapsed_;
    }

  private:
    Stats* stats_;
    std::string stage_;
    std::chrono::steady_clock::time_point start_;
    bool stopped_ = false;
    double elapsed_ = 0.0;
};

}  // namespace holo
