#include "holo/propagate/fft.h"

#include <fftw3.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <vector>
#include <filesystem>
#include <system_error>

#include "holo/util/error.h"
#include "holo/util/timing.h"

namespace holo {

int FftFriendlySize(int n) {
    if (n <= 1) return 1;
    for (int m = n;; ++m) {
        int r = m;
        for (int factor : {2, 3, 5, 7})
            while (r % factor == 0) r /= factor;
        if (r == 1) return m;
    }
}

std::string ResolveCacheDirectory(const std::string& configured) {
    if (!configured.empty()) return configured;
    if (const char* env = std::getenv("HOLO_CACHE_DIR"); env && *env) return env;
    if (const char* home = std::getenv("HOME"); home && *home)
        return (std::filesystem::path(home) / ".cache" / "holo").string();
    return {};
}

std::unique_lock<std::mutex> FftwLock() {
    // Never destroyed: static propagators (SharedPropagator) destroy their plans at exit, after
    // function-local statics constructed later than them, such as this one, are gone.
    static std::mutex* mutex = new std::mutex;
    std::unique_lock<std::mutex> lock(*mutex);
    static bool initialised = false;
    if (!initialised) {
        HOLO_CHECK_MSG(fftwf_init_threads() != 0, "fftwf_init_threads failed");
        // Other stages may plan their own transforms without our lock; this makes FFTW guard
        // its planner itself as well.
        fftwf_make_planner_thread_safe();
        initialised = true;
    }
    return lock;
}

FftPlanStats& FftPlanStats::operator+=(const FftPlanStats& other) {
    plansEstimated += other.plansEstimated;
    plansMeasured += other.plansMeasured;
    plansFromWisdom += other.plansFromWisdom;
    wisdomSaves += other.wisdomSaves;
    wisdomSaveFailures += other.wisdomSaveFailures;
    return *this;
}

// ---- FftPlanPair ----

FftPlanPair::~FftPlanPair() {
    auto lock = FftwLock();
    if (forward_) fftwf_destroy_plan(static_cast<fftwf_plan>(forward_));
    if (backward_) fftwf_destroy_plan(static_cast<fftwf_plan>(backward_));
}

namespace {

fftwf_complex* AsFftw(Complex* data) { return reinterpret_cast<fftwf_complex*>(data); }

void CheckAlignment(const Complex* data, int planned) {
    int alignment = fftwf_alignment_of(reinterpret_cast<float*>(const_cast<Complex*>(data)));
    HOLO_CHECK_MSG(alignment == planned, "field data is not aligned as the FFT plan's buffer was");
}

}  // namespace

std::string FftPlanPair::Description() const {
    auto lock = FftwLock();
    std::string text;
    for (void* p : {forward_, backward_}) {
        char* plan = fftwf_sprint_plan(static_cast<fftwf_plan>(p));
        text += plan ? plan : "";
        text += '\n';
        std::free(plan);
    }
    return text;
}

void FftPlanPair::Forward(Complex* data) const {
    CheckAlignment(data, alignment_);
    fftwf_execute_dft(static_cast<fftwf_plan>(forward_), AsFftw(data), AsFftw(data));
}

void FftPlanPair::Backward(Complex* data) const {
    CheckAlignment(data, alignment_);
    fftwf_execute_dft(static_cast<fftwf_plan>(backward_), AsFftw(data), AsFftw(data));
}

// ---- FftPlanCache ----

FftPlanCache::FftPlanCache(std::string cacheDir, int threads, FftPlanner planner)
    : cacheDir_(std::move(cacheDir)), threads_(threads), planner_(planner) {
    HOLO_CHECK(threads_ >= 1);
}

FftPlanCache::~FftPlanCache() = default;

std::string FftPlanCache::WisdomPath() const {
    if (cacheDir_.empty()) return {};
    return (std::filesystem::path(cacheDir_) / "fftw3f.wisdom").string();
}

std::shared_ptr<const FftPlanPair> FftPlanCache::Get(int nx, int ny) {
    HOLO_CHECK(nx >= 1 && ny >= 1);
    std::lock_guard<std::mutex> guard(mutex_);
    for (const Entry& e : plans_)
        if (e.nx == nx && e.ny == ny) return e.plans;
    auto plans = Make(nx, ny, false);
    plans_.push_back({nx, ny, plans});
    return plans;
}

std::shared_ptr<const FftPlanPair> FftPlanCache::Measure(int nx, int ny) {
    HOLO_CHECK(nx >= 1 && ny >= 1);
    HOLO_CHECK_MSG(planner_ == FftPlanner::Measure, "FftPlanCache::Measure needs FftPlanner::Measure");
    std::lock_guard<std::mutex> guard(mutex_);
    return Make(nx, ny, true);
}

namespace {

// Whether FFTW's in-memory wisdom may hold measured plans (guarded by FftwLock). FFTW_ESTIMATE
// uses wisdom from a more patient planner where it has some, for the problem and for its
// sub-problems, so an Estimate plan made after a Measure one in the same process could differ
// from one made in a fresh process.
bool measuredWisdomInMemory = false;

}  // namespace

std::shared_ptr<const FftPlanPair> FftPlanCache::Make(int nx, int ny, bool measureNow) {
    auto lock = FftwLock();
    const bool useWisdom = planner_ == FftPlanner::Measure;
    if (useWisdom) {
        // Read before every new plan (a few kilobytes): another process or Estimate plans in
        // this one may have changed what FFTW holds since.
        LoadWisdomLocked();
        measuredWisdomInMemory = true;
    } else if (measuredWisdomInMemory) {
        fftwf_forget_wisdom();  // what was measured is on disk (saved after every measurement)
        measuredWisdomInMemory = false;
    }

    // FFTW_MEASURE overwrites the arrays it plans on: plan on scratch, never on caller data.
    std::size_t n = std::size_t(nx) * std::size_t(ny);
    auto* scratch = static_cast<fftwf_complex*>(fftwf_malloc(sizeof(fftwf_complex) * n));
    HOLO_CHECK_MSG(scratch != nullptr, "fftwf_malloc failed");
    fftwf_plan_with_nthreads(threads_);

    std::shared_ptr<FftPlanPair> pair(new FftPlanPair());
    pair->nx_ = nx;
    pair->ny_ = ny;
    pair->alignment_ = fftwf_alignment_of(reinterpret_cast<float*>(scratch));

    // FFTW's 2D planner takes (rows, columns) for row-major data.
    auto plan = [&](int sign, unsigned flags) {
        return fftwf_plan_dft_2d(ny, nx, scratch, scratch, sign, flags);
    };
    auto destroy = [](fftwf_plan& p) {
        if (p) fftwf_destroy_plan(p);
        p = nullptr;
    };
    // Both transforms from wisdom, or both made now: never one of each.
    fftwf_plan forward = nullptr, backward = nullptr;
    bool fromWisdom = false;
    if (useWisdom) {
        forward = plan(FFTW_FORWARD, FFTW_MEASURE | FFTW_WISDOM_ONLY);
        backward = plan(FFTW_BACKWARD, FFTW_MEASURE | FFTW_WISDOM_ONLY);
        fromWisdom = forward && backward;
        if (!fromWisdom) {
            destroy(forward);
            destroy(backward);
        }
    }
    // Measuring takes seconds (FFTW_MEASURE times candidate plans): only when asked for
    // (holo bench --plan), never in the middle of a run.
    const unsigned flags = measureNow ? FFTW_MEASURE : FFTW_ESTIMATE;
    if (!fromWisdom) {
        forward = plan(FFTW_FORWARD, flags);
        backward = plan(FFTW_BACKWARD, flags);
    }
    fftwf_free(scratch);
    // Assign before checking, so that the pair's destructor frees whichever plan exists.
    pair->forward_ = forward;
    pair->backward_ = backward;
    lock.unlock();
    HOLO_CHECK_MSG(forward && backward, "FFTW could not plan a transform");
    lock.lock();

    if (fromWisdom) {
        ++stats_.plansFromWisdom;
    } else if (measureNow) {
        ++stats_.plansMeasured;
        SaveWisdomLocked();
    } else {
        ++stats_.plansEstimated;
    }
    return pair;
}

void FftPlanCache::LoadWisdomLocked() {
    std::string path = WisdomPath();
    std::error_code ec;
    if (path.empty() || !std::filesystem::exists(path, ec)) return;
    // A corrupt or foreign file is ignored: wisdom only saves time.
    fftwf_import_wisdom_from_filename(path.c_str());
}

void FftPlanCache::SaveWisdomLocked() {
    std::string path = WisdomPath();
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(cacheDir_, ec);
    // Merge what another process may have saved meanwhile, then write a temporary file and
    // rename it over the old one: readers see either the old file or the new, never half.
    if (std::filesystem::exists(path, ec)) fftwf_import_wisdom_from_filename(path.c_str());
    static std::atomic<int> counter{0};
    std::string temp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    bool ok = fftwf_export_wisdom_to_filename(temp.c_str()) != 0;
    if (ok) {
        std::filesystem::rename(temp, path, ec);
        ok = !ec;
    }
    if (!ok) {
        std::filesystem::remove(temp, ec);
        ++stats_.wisdomSaveFailures;
        return;
    }
    ++stats_.wisdomSaves;
}

FftPlanStats FftPlanCache::Stats() const {
    std::lock_guard<std::mutex> guard(mutex_);
    return stats_;
}

void FftPlanCache::Clear() {
    std::vector<Entry> old;
    {
        std::lock_guard<std::mutex> guard(mutex_);
        old.swap(plans_);
    }
    // Plans are destroyed here (under FftwLock, in ~FftPlanPair) unless still in use.
}

PlanComparison PrepareAndComparePlans(const std::string& cacheDir, int threads, int nx, int ny, int repetitions) {
    HOLO_CHECK(repetitions >= 1);
    PlanComparison result;
    result.nx = nx;
    result.ny = ny;
    FftPlanCache estimateCache(cacheDir, threads, FftPlanner::Estimate);
    std::shared_ptr<const FftPlanPair> estimated = estimateCache.Get(nx, ny);
    FftPlanCache measureCache(cacheDir, threads, FftPlanner::Measure);
    auto start = std::chrono::steady_clock::now();
    std::shared_ptr<const FftPlanPair> measured = measureCache.Measure(nx, ny);
    result.planningSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.fromWisdom = measureCache.Stats().plansFromWisdom > 0;

    ComplexPlane field(nx, ny);
    auto pairMs = [&](const FftPlanPair& plans) {
        for (std::size_t i = 0; i < field.size(); ++i) field.data[i] = Complex(float(i % 7) * 1e-3f, 0.0f);
        auto t0 = std::chrono::steady_clock::now();
        plans.Forward(field.data.data());
        plans.Backward(field.data.data());
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    };
    pairMs(*estimated);  // warm-up: page faults, caches
    pairMs(*measured);
    std::vector<double> e, m;
    for (int r = 0; r < repetitions; ++r) {
        e.push_back(pairMs(*estimated));
        m.push_back(pairMs(*measured));
    }
    result.estimatedMs = Median(e);
    result.measuredMs = Median(m);
    return result;
}

}  // namespace holo
