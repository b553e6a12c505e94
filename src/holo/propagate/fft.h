// FFTW3 single precision, as the propagation stage uses it: in-place 2D complex transforms
// planned on a scratch buffer (planning never touches caller data).
//
// Planner modes (docs/propagation.md "FFT plans"). Planning never measures during a run: no
// first-frame stall.
//  - FftPlanner::Estimate, the default: FFTW_ESTIMATE, no wisdom read or written. The plans
//    depend only on the grid size (and FFTW's build and the CPU's SIMD), not on the cache or
//    the thread count (measured: AsmDeterminism.*), so neither do a run's output bytes.
//  - FftPlanner::Measure, opt-in: plans from FFTW wisdom in the cache directory where it has
//    them (about 1.6 to 1.9 times faster at holo's grid sizes), FFTW_ESTIMATE where not.
//    Measure() makes them (FFTW_MEASURE, seconds per size; `holo bench --plan`) and saves the
//    wisdom. Measured plans differ in the last bits of most values from estimated ones and
//    from each other (thread count, timing noise): output bytes then depend on the wisdom.
//
// FFTW's planner is not thread-safe; every planner call in holo goes through FftwLock().
// Executing a plan on new arrays (fftwf_execute_dft) is thread-safe and needs no lock.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "holo/core/options.h"
#include "holo/util/aligned.h"

namespace holo {

// Smallest m >= n of the form 2^a 3^b 5^c 7^d, the sizes FFTW transforms fastest; 1 for n <= 1.
int FftFriendlySize(int n);

// The cache directory for FFTW wisdom: `configured` when not empty (PropagateOptions::cacheDir),
// else $HOLO_CACHE_DIR, else $HOME/.cache/holo; empty when none of these is set.
std::string ResolveCacheDirectory(const std::string& configured);

// The lock that serialises FFTW planner calls (plan creation and destruction, wisdom), and
// the one-time FFTW initialisation (threads, thread-safe planner) done on first use.
std::unique_lock<std::mutex> FftwLock();

// Counters of FFT planning, for tests and --stats.
// A plan counts once for its forward and backward transform.
struct FftPlanStats {
    int64_t plansEstimated = 0;   // plans made with FFTW_ESTIMATE
    int64_t plansMeasured = 0;    // plans measured by Measure() (FFTW_MEASURE)
    int64_t plansFromWisdom = 0;  // FftPlanner::Measure: plans rebuilt from wisdom without measuring
    int64_t wisdomSaves = 0;      // wisdom files written
    int64_t wisdomSaveFailures = 0;
    int64_t PlansCreated() const { return plansEstimated + plansMeasured + plansFromWisdom; }
    FftPlanStats& operator+=(const FftPlanStats& other);
};

// A forward and a backward in-place 2D transform of one grid size (nx columns, ny rows,
// row-major interleaved complex float), unnormalised: FFTW's forward is exp(-j 2 pi k n / N).
class FftPlanPair {
  public:
    ~FftPlanPair();
    FftPlanPair(const FftPlanPair&) = delete;
    FftPlanPair& operator=(const FftPlanPair&) = delete;

    int Width() const { return nx_; }
    int Height() const { return ny_; }
    // FFTW's description of both plans (fftwf_sprint_plan): what fixes their arithmetic.
    std::string Description() const;
    // Transform `data` (nx * ny values, aligned as ComplexPlane data is) in place.
    void Forward(Complex* data) const;
    void Backward(Complex* data) const;

  private:
    friend class FftPlanCache;
    FftPlanPair() = default;
    int nx_ = 0, ny_ = 0;
    int alignment_ = 0;  // fftwf_alignment_of of the planning buffer
    void* forward_ = nullptr;
    void* backward_ = nullptr;
};

// Plans per (nx, ny), made with `threads` FFTW threads. With FftPlanner::Measure, wisdom is
// loaded from `cacheDir`/fftw3f.wisdom before the first plan and saved (merged, temp file +
// rename) after every Measure(). Thread-safe.
class FftPlanCache {
  public:
    FftPlanCache(std::string cacheDir, int threads, FftPlanner planner = FftPlanner::Estimate);
    ~FftPlanCache();

    // The plans of the grid size, made on first use (from wisdom or FFTW_ESTIMATE).
    std::shared_ptr<const FftPlanPair> Get(int nx, int ny);
    // FftPlanner::Measure only: plans measured now (or from wisdom where it has them) and the
    // wisdom saved, for later Get() calls and processes. Get()'s cached plans stay as they were.
    std::shared_ptr<const FftPlanPair> Measure(int nx, int ny);
    FftPlanStats Stats() const;
    void Clear();
    const std::string& CacheDirectory() const { return cacheDir_; }
    std::string WisdomPath() const;
    int Threads() const { return threads_; }
    FftPlanner Planner() const { return planner_; }

  private:
    std::shared_ptr<const FftPlanPair> Make(int nx, int ny, bool measureNow);
    void LoadWisdomLocked();
    void SaveWisdomLocked();

    std::string cacheDir_;
    int threads_;
    FftPlanner planner_;
    mutable std::mutex mutex_;  // guards plans_ and stats_; taken before FftwLock(), never after
    struct Entry {
        int nx, ny;
        std::shared_ptr<const FftPlanPair> plans;
    };
    std::vector<Entry> plans_;
    FftPlanStats stats_;
};

// `holo bench --plan`: measures the plans of an nx x ny grid with FftPlanner::Measure (saving
// the wisdom in `cacheDir`, or taking it from there) and times a forward + backward pair of
// them against the FFTW_ESTIMATE plans, interleaved, median of `repetitions`.
struct PlanComparison {
    int nx = 0, ny = 0;
    double planningSeconds = 0.0;  // Measure(): seconds (near 0 when the wisdom had it)
    bool fromWisdom = false;
    double estimatedMs = 0.0, measuredMs = 0.0;  // median forward + backward pair
};
PlanComparison PrepareAndComparePlans(const std::string& cacheDir, int threads, int nx, int ny, int repetitions);

}  // namespace holo
