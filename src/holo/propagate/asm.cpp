#include "holo/propagate/asm.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <thread>

#include <fftw3.h>
#include <fmt/core.h>

#include "holo/core/slm.h"
#include "holo/propagate/transfer_cache.h"
#include "holo/propagate/transfer_fill.h"
#include "holo/util/error.h"

namespace holo {

// ---- The band limit (Matsushima and Shimobaba 2009, Sec. 3) ----
//
// The transfer function H(u, v) = exp(j phi), phi = 2 pi z w(u, v), w = sqrt(1/lambda^2 - u^2 - v^2),
// is sampled on the FFT grid at spacing du = 1 / (nx p). Seen as a signal over u, its local
// frequency is
//     f_u = (1 / 2 pi) d phi / d u = -z u / w(u, v),
// which is also where (in metres) the plane wave u ends up after travelling z: the impulse
// response's lateral extent. Sampling at du represents local frequencies up to 1 / (2 du) only
// (Nyquist; equivalently the impulse response must fit in half the FFT window, nx p / 2, or it
// wraps around), so H is kept only where |f_u| <= 1 / (2 du). On the axis v = 0:
//     z^2 u^2 / (1/lambda^2 - u^2) <= 1 / (2 du)^2
//     u^2 ((2 du z)^2 + 1) <= 1 / lambda^2
//     |u| <= u_lim = 1 / (lambda sqrt((2 du z)^2 + 1)),
// and likewise |v| <= v_lim with dv = 1 / (ny p). As in the paper the pass band is the rectangle
// |u| <= u_lim, |v| <= v_lim. The paper writes du = 1 / (2 S) for a source of width S on a window
// doubled by zero padding; here du is the spacing of whatever grid the caller padded to, which is
// the same thing for Padding::Double and the right thing for the guard band.
double BandLimitFrequency(double wavelength, double z, double frequencySpacing) {
    double t = 2.0 * frequencySpacing * z;
    return 1.0 / (wavelength * std::sqrt(t * t + 1.0));
}

std::complex<double> TransferValue(double fx, double fy, double wavelength, double z, double pitch,
                                   double uLimit, double vLimit, const Pupil* pupil) {
    if (std::abs(fx) > uLimit || std::abs(fy) > vLimit) return 0.0;
    if (pupil && !PupilPasses(*pupil, fx, fy, pitch)) return 0.0;
    double w2 = 1.0 / (wavelength * wavelength) - fx * fx - fy * fy;
    if (w2 <= 0.0) return 0.0;  // evanescent: decays within a wavelength, removed
    // phi = 2 pi z w: reduce the cycles z w (up to ~1e4) to a fraction before the sine.
    double cycles = z * std::sqrt(w2);
    double phase = kTwoPi * (cycles - std::nearbyint(cycles));
    return {std::cos(phase), std::sin(phase)};
}

int GuardPixels(double wavelength, double z, double pitch) {
    double sinThetaMax = wavelength / (2.0 * pitch);
    if (!(sinThetaMax < 1.0))
        ThrowInput("wavelength {} is not below 2 * pitch = {}: the grating equation has no angle", wavelength,
                   2.0 * pitch);
    // The same expression as GuardBandPixels (core/options.cpp), so the two agree.
    double guard = std::abs(z) * std::tan(std::asin(sinThetaMax)) / pitch;
    return int(std::ceil(guard - 1e-9));
}

namespace {

int FloorHalf(int n) { return n >= 0 ? n / 2 : -((-n + 1) / 2); }

void CheckPhysics(double wavelength, double z, double pitch, const Pupil* pupil) {
    if (!(wavelength > 0.0) || !std::isfinite(wavelength))
        ThrowInput("propagation wavelength {} must be a positive length in metres", wavelength);
    if (!(pitch > 0.0) || !std::isfinite(pitch))
        ThrowInput("propagation pitch {} must be a positive length in metres", pitch);
    if (!std::isfinite(z)) ThrowInput("propagation distance {} must be finite", z);
    if (pupil) {
        if (!std::isfinite(pupil->cx) || !std::isfinite(pupil->cy))
            ThrowInput("pupil centre ({}, {}) must be finite", pupil->cx, pupil->cy);
        if (!(pupil->radius > 0.0) || !std::isfinite(pupil->radius))
            ThrowInput("pupil radius {} must be positive (units of 1 / (2 pitch))", pupil->radius);
    }
}

// The complex multiplies, on floats so that the compiler vectorises them (std::complex's
// operator* handles inf/nan and does not). `__restrict`: in, out and transfer never overlap.
void MultiplyInPlaceKernel(float* __restrict field, const float* __restrict transfer, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        float a = field[2 * i], b = field[2 * i + 1];
        float c = transfer[2 * i], d = transfer[2 * i + 1];
        field[2 * i] = a * c - b * d;
        field[2 * i + 1] = a * d + b * c;
    }
}

void MultiplyKernel(float* __restrict out, const float* __restrict in, const float* __restrict transfer,
                    std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        float a = in[2 * i], b = in[2 * i + 1];
        float c = transfer[2 * i], d = transfer[2 * i + 1];
        out[2 * i] = a * c - b * d;
        out[2 * i + 1] = a * d + b * c;
    }
}

int ResolveThreads(int threads) {
    if (threads > 0) return threads;
    return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

PaddedLayout ChoosePaddedLayout(int inWidth, int inHeight, int outWidth, int outHeight, double wavelength,
                                double maxAbsZ, double pitch, Padding padding) {
    HOLO_CHECK(inWidth >= 1 && inHeight >= 1 && outWidth >= 1 && outHeight >= 1);
    PaddedLayout layout;
    // One axis: the grid size n, the input offset, the output offset.
    auto axis = [&](int in, int out, int& grid, int& inOffset, int& outOffset) {
        int base = std::max(in, out);
        int wanted = padding == Padding::Double   ? 2 * base
                     : padding == Padding::Linear ? in + out - 1
                                                  : base + 2 * GuardPixels(wavelength, maxAbsZ, pitch);
        grid = FftFriendlySize(wanted);
        for (;;) {
            inOffset = (grid - in) / 2;
            outOffset = inOffset + FloorHalf(in - out);
            if (outOffset >= 0 && outOffset + out <= grid) return;
            grid = FftFriendlySize(grid + 1);  // only when z = 0 and the sizes' parities differ
        }
    };
    axis(inWidth, outWidth, layout.gridWidth, layout.inX, layout.outX);
    axis(inHeight, outHeight, layout.gridHeight, layout.inY, layout.outY);
    return layout;
}

void EmbedWindow(const ComplexPlane& in, ComplexPlane& grid, int x0, int y0) {
    HOLO_CHECK(x0 >= 0 && y0 >= 0 && x0 + in.width <= grid.width && y0 + in.height <= grid.height);
    for (int j = 0; j < grid.height; ++j) {
        Complex* row = &grid.data[std::size_t(j) * grid.width];
        int inRow = j - y0;
        if (inRow < 0 || inRow >= in.height) {
            std::fill(row, row + grid.width, Complex(0.0f));
            continue;
        }
        std::fill(row, row + x0, Complex(0.0f));
        const Complex* src = &in.data[std::size_t(inRow) * in.width];
        std::copy(src, src + in.width, row + x0);
        std::fill(row + x0 + in.width, row + grid.width, Complex(0.0f));
    }
}

ComplexPlane CropWindow(const ComplexPlane& grid, int x0, int y0, int width, int height) {
    HOLO_CHECK(x0 >= 0 && y0 >= 0 && x0 + width <= grid.width && y0 + height <= grid.height);
    ComplexPlane out(width, height);
    for (int j = 0; j < height; ++j) {
        const Complex* src = &grid.data[std::size_t(j + y0) * grid.width + x0];
        std::copy(src, src + width, &out.data[std::size_t(j) * width]);
    }
    return out;
}

namespace {

// H times `norm` at the bins (k refine + q) of a `refine` times finer grid, k the signed bins of
// the spec's grid: together the refine^2 (qx, qy) cover every bin of the finer grid once. The
// finer grid's band limit: its window, `refine` times as wide, has room for a kernel as much
// wider (Matsushima's condition is on the grid that is sampled). Parallel over rows (TBB, in
// the caller's arena); each row vectorised (transfer_fill.h).
void FillTransferBins(const TransferSpec& spec, int refine, int qx, int qy, double norm, Complex* values) {
    const int fineX = refine * spec.nx, fineY = refine * spec.ny;
    const double du = 1.0 / (fineX * spec.pitch), dv = 1.0 / (fineY * spec.pitch);
    const bool limited = spec.bandLimit == BandLimit::Matsushima;
    TransferRow row;
    row.wavelength = spec.wavelength;
    row.z = spec.z;
    row.pitch = spec.pitch;
    row.uLimit = limited ? BandLimitFrequency(spec.wavelength, spec.z, du) : std::numeric_limits<double>::infinity();
    row.vLimit = limited ? BandLimitFrequency(spec.wavelength, spec.z, dv) : std::numeric_limits<double>::infinity();
    row.pupil = spec.pupil ? &*spec.pupil : nullptr;
    row.norm = norm;
    auto signedBin = [](int k, int n) { return 2 * k < n ? k : k - n; };
    std::vector<double> fx(spec.nx);
    for (int kx = 0; kx < spec.nx; ++kx) fx[kx] = double(signedBin(kx, spec.nx) * refine + qx) * du;
    // Rows ky and ny - ky have frequencies fy and -fy. Where the fine grid's offset qy is 0 and
    // the pupil (if any) is centred in y, the row's values depend on fy only through fy^2, |fy|
    // and (fy / f_max)^2, which are the same bits for -fy: the upper half of the rows is computed
    // and the lower half copied from its mirror, the same values at half the cost.
    const bool mirrored = qy == 0 && (!row.pupil || row.pupil->cy == 0.0);
    const int computed = mirrored ? spec.ny / 2 + 1 : spec.ny;  // rows 0 .. ny/2: signed bins >= 0
    tbb::parallel_for(tbb::blocked_range<int>(0, computed, 8), [&](const tbb::blocked_range<int>& rows) {
        TransferRow r = row;
        for (int ky = rows.begin(); ky != rows.end(); ++ky) {
            // Rows count downward while y counts upward: the row frequency is -fy.
            r.fy = -double(signedBin(ky, spec.ny) * refine + qy) * dv;
            FillTransferRow(r, fx.data(), spec.nx, &values[std::size_t(ky) * spec.nx]);
        }
    });
    if (!mirrored) return;
    // Row ky > ny/2 has signed bin ky - ny, the mirror of row ny - ky (< ny/2).
    tbb::parallel_for(tbb::blocked_range<int>(computed, spec.ny, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int ky = rows.begin(); ky != rows.end(); ++ky) {
            const Complex* from = &values[std::size_t(spec.ny - ky) * spec.nx];
            std::copy(from, from + spec.nx, &values[std::size_t(ky) * spec.nx]);
        }
    });
}

}  // namespace

void BuildTransferFunction(const TransferSpec& spec, Complex* values) {
    // The inverse FFT is unnormalised: fold 1/(nx ny) in here.
    FillTransferBins(spec, 1, 0, 0, 1.0 / (double(spec.nx) * double(spec.ny)), values);
}

// ---- AsmPropagator ----

// A cached transfer function: interleaved complex float on the FFT grid's layout (row ky,
// column kx, FFTW's order), 1/(nx ny) included.
struct AsmPropagator::Transfer {
    struct Free {
        void operator()(Complex* p) const { std::free(p); }
    };
    const Complex* values = nullptr;  // into `built` or `mapped`
    std::size_t count = 0;
    std::unique_ptr<Complex[], Free> built;  // not zeroed first: every value is written
    // Where AlignedVector puts it (util/aligned.h): 64-byte aligned, so the multiply and FFTW's
    // SIMD see the same alignment; on 2 MiB pages from kHugeAllocation bytes on, so that a
    // fresh transfer function (25 MB for the guard band's 2240 x 1400) faults in a dozen huge
    // pages while it is filled instead of 6000 small ones.
    void Allocate() { built.reset(AlignedAllocator<Complex>().allocate(count == 0 ? 1 : count)); }
    std::unique_ptr<MappedTransfer> mapped;  // read from the disk cache
    std::size_t Bytes() const { return count * sizeof(Complex); }
};

AsmPropagator::AsmPropagator(AsmSettings settings) { Configure(std::move(settings)); }

AsmPropagator::~AsmPropagator() = default;

void AsmPropagator::Configure(AsmSettings settings) {
    int threads = ResolveThreads(settings.threads);
    std::string cacheDir = ResolveCacheDirectory(settings.cacheDir);
    std::lock_guard<std::mutex> guard(mutex_);
    if (!plans_ || threads != threads_ || cacheDir != plans_->CacheDirectory() ||
        settings.planner != plans_->Planner()) {
        if (plans_) stats_.fft += plans_->Stats();  // keep the counters of the plans made so far
        // Transfer functions built with the old plans (Refined) would not be what the new
        // ones build: drop them too.
        transfers_.clear();
        transferBytes_ = 0;
        threads_ = threads;
        plans_ = std::make_unique<FftPlanCache>(cacheDir, threads, settings.planner);
        arena_ = std::make_unique<tbb::task_arena>(threads);
    }
    transferCacheBytes_ = settings.transferCacheBytes;
    transferDiskBytes_ = settings.transferDiskBytes;
}

std::string AsmPropagator::CacheDirectory() const {
    std::lock_guard<std::mutex> guard(mutex_);
    return plans_->CacheDirectory();
}

std::string AsmPropagator::WisdomPath() const {
    std::lock_guard<std::mutex> guard(mutex_);
    return plans_->WisdomPath();
}

AsmStats AsmPropagator::Stats() const {
    std::lock_guard<std::mutex> guard(mutex_);
    AsmStats s = stats_;
    s.fft += plans_->Stats();
    return s;
}

void AsmPropagator::ClearCache() {
    std::vector<TransferEntry> old;
    {
        std::lock_guard<std::mutex> guard(mutex_);
        old.swap(transfers_);
        transferBytes_ = 0;
        plans_->Clear();
    }
}

std::shared_ptr<const FftPlanPair> AsmPropagator::GetPlans(int nx, int ny) {
    FftPlanCache* plans;
    {
        std::lock_guard<std::mutex> guard(mutex_);
        plans = plans_.get();
    }
    return plans->Get(nx, ny);
}

namespace {

// Everything the bytes of a Refined transfer function depend on, as text (transfer_cache.h):
// the spec, the refinement, the FFT plans that build it and the SIMD target of the fill.
// Bump the version when the construction changes.
std::string RefinedTransferKey(const TransferSpec& spec, const FftPlanPair& plans) {
    std::string pupil = spec.pupil ? fmt::format("{:a} {:a} {:a}", spec.pupil->cx, spec.pupil->cy, spec.pupil->radius)
                                   : std::string("none");
    return fmt::format(
        "holo refined transfer v1\nwavelength {:a}\nz {:a}\npitch {:a}\ngrid {} {}\npupil {}\nband_limit {}\n"
        "refinement {}\nfill {}\nfftw {}\nplans\n{}",
        spec.wavelength, spec.z, spec.pitch, spec.nx, spec.ny, pupil, int(spec.bandLimit), kTransferRefinement,
        TransferFillTarget(), fftwf_version, plans.Description());
}

}  // namespace

std::shared_ptr<const AsmPropagator::Transfer> AsmPropagator::GetTransfer(const TransferSpec& spec) {
    {
        std::lock_guard<std::mutex> guard(mutex_);
        for (TransferEntry& e : transfers_)
            if (e.spec == spec) {
                e.lastUse = ++useClock_;
                ++stats_.transfersReused;
                return e.transfer;
            }
    }

    // Build outside the lock (two threads may build the same key; the first stored wins).
    // Refined ones are mapped from the disk cache where it has them (five FFTs saved).
    auto transfer = std::make_shared<Transfer>();
    transfer->count = std::size_t(spec.nx) * std::size_t(spec.ny);
    if (spec.sampling == TransferSampling::Refined && transferDiskBytes_ > 0) {
        std::string key = RefinedTransferKey(spec, *GetPlans(spec.nx, spec.ny));
        transfer->mapped = MapTransferFile(TransferCachePath(CacheDirectory(), key), key, transfer->count);
    }
    if (transfer->mapped) {
        transfer->values = transfer->mapped->Values();
    } else {
        transfer->Allocate();
        MakeTransfer(spec, transfer->built.get());
        transfer->values = transfer->built.get();
    }

    std::vector<TransferEntry> evicted;  // freed after the lock is released
    std::lock_guard<std::mutex> guard(mutex_);
    for (TransferEntry& e : transfers_)
        if (e.spec == spec) {
            e.lastUse = ++useClock_;
            ++stats_.transfersReused;
            return e.transfer;
        }
    ++(transfer->mapped ? stats_.transfersLoaded : stats_.transfersBuilt);
    transfers_.push_back({spec, transfer, ++useClock_});
    transferBytes_ += transfer->Bytes();
    // Least recently used first; the one just built always stays.
    while (transferBytes_ > transferCacheBytes_ && transfers_.size() > 1) {
        auto oldest = std::min_element(
            transfers_.begin(), transfers_.end() - 1,
            [](const TransferEntry& a, const TransferEntry& b) { return a.lastUse < b.lastUse; });
        transferBytes_ -= oldest->transfer->Bytes();
        evicted.push_back(std::move(*oldest));
        transfers_.erase(oldest);
        ++stats_.transfersEvicted;
    }
    return transfer;
}

void AsmPropagator::CopyTransfer(const TransferSpec& spec, Complex* values) {
    std::shared_ptr<const Transfer> transfer = GetTransfer(spec);
    std::copy(transfer->values, transfer->values + transfer->count, values);
}

void AsmPropagator::MakeTransfer(const TransferSpec& spec, Complex* values) {
    const std::size_t n = std::size_t(spec.nx) * std::size_t(spec.ny);
    if (spec.sampling != TransferSampling::Refined) {
        arena_->execute([&] { FillTransferBins(spec, 1, 0, 0, 1.0 / double(n), values); });
        return;
    }
    // Refined: four FFTs of the grid, then saved for later processes.
    auto plans = GetPlans(spec.nx, spec.ny);
    std::string path, key;
    if (transferDiskBytes_ > 0) {
        key = RefinedTransferKey(spec, *plans);
        path = TransferCachePath(CacheDirectory(), key);
    }
    arena_->execute([&] { BuildRefinedTransfer(spec, *plans, values); });
    if (path.empty() || !SaveTransferFile(path, key, values, n, transferDiskBytes_)) return;
    std::lock_guard<std::mutex> guard(mutex_);
    ++stats_.transfersSaved;
}

// TransferSampling::Refined. With P = kTransferRefinement and N = nx ny, the kernel of the P
// times finer grid at signed offset (n, m) is
//     h(n, m) = 1 / (P^2 N) sum_{qx, qy} exp(j 2 pi (qx n / (P nx) + qy m / (P ny))) B_q(n, m),
// B_q the unnormalised inverse FFT on this grid of H at the finer bins k P + q. Kept for the
// signed offsets of this grid only (|d| < n/2, not periodised), its forward FFT divided by N is
// the transfer function: PropagateInPlace multiplies by it and inverse-transforms unnormalised.
// The q = (0, 0) term needs no transform: B_0 is periodic with the grid, so its forward FFT
// is N H_0 exactly, and it is added to the spectrum directly (one inverse FFT saved of five).
void AsmPropagator::BuildRefinedTransfer(const TransferSpec& spec, const FftPlanPair& plans, Complex* values) {
    constexpr int refine = kTransferRefinement;
    const std::size_t n = std::size_t(spec.nx) * std::size_t(spec.ny);
    AlignedVector<Complex> part(n);
    std::fill(values, values + n, Complex(0.0f));
    auto signedBin = [](int k, int size) { return 2 * k < size ? k : k - size; };
    std::vector<std::complex<double>> rampX(spec.nx);
    for (int qy = 0; qy < refine; ++qy)
        for (int qx = 0; qx < refine; ++qx) {
            if (qx == 0 && qy == 0) continue;
            FillTransferBins(spec, refine, qx, qy, 1.0, part.data());
            plans.Backward(part.data());
            for (int x = 0; x < spec.nx; ++x)
                rampX[x] = std::polar(1.0, kTwoPi * qx * signedBin(x, spec.nx) / double(refine * spec.nx));
            tbb::parallel_for(tbb::blocked_range<int>(0, spec.ny, 8), [&](const tbb::blocked_range<int>& rows) {
                for (int y = rows.begin(); y != rows.end(); ++y) {
                    std::complex<double> rampY =
                        std::polar(1.0, kTwoPi * qy * signedBin(y, spec.ny) / double(refine * spec.ny));
                    Complex* out = &values[std::size_t(y) * spec.nx];
                    const Complex* in = &part[std::size_t(y) * spec.nx];
                    for (int x = 0; x < spec.nx; ++x) {
                        std::complex<double> r = rampY * rampX[x];
                        out[x] += in[x] * Complex(float(r.real()), float(r.imag()));
                    }
                }
            });
        }
    plans.Forward(values);
    // 1 / (P^2 N) for the kernel, 1 / N for the unnormalised inverse FFT of a propagation; the
    // q = 0 term, N H_0 after the forward FFT, gets the same factor: H_0 / (P^2 N).
    const double norm = 1.0 / (double(refine) * refine * double(n));
    FillTransferBins(spec, refine, 0, 0, norm, part.data());
    const float spectrumNorm = float(norm / double(n));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, std::size_t(1) << 14),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i)
                              values[i] = values[i] * spectrumNorm + part[i];
                      });
}

template <class Chunk>
void AsmPropagator::ForChunks(std::size_t n, Chunk&& chunk) {
    constexpr std::size_t kGrain = std::size_t(1) << 15;
    if (threads_ == 1 || n < 2 * kGrain) {
        chunk(std::size_t(0), n);
        return;
    }
    arena_->execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                          [&](const tbb::blocked_range<std::size_t>& r) { chunk(r.begin(), r.end()); });
    });
}

void AsmPropagator::Multiply(Complex* out, const Complex* in, const Complex* transfer, std::size_t n) {
    auto* o = reinterpret_cast<float*>(out);
    auto* i = reinterpret_cast<const float*>(in);
    auto* t = reinterpret_cast<const float*>(transfer);
    auto chunk = [&](std::size_t begin, std::size_t end) {
        if (out == in)
            MultiplyInPlaceKernel(o + 2 * begin, t + 2 * begin, end - begin);
        else
            MultiplyKernel(o + 2 * begin, i + 2 * begin, t + 2 * begin, end - begin);
    };
    ForChunks(n, chunk);
}

void AsmPropagator::Forward(ComplexPlane& field) {
    HOLO_CHECK(field.width >= 1 && field.height >= 1 &&
               field.size() == std::size_t(field.width) * field.height);
    GetPlans(field.width, field.height)->Forward(field.data.data());
}

void AsmPropagator::FromSpectrum(const ComplexPlane& spectrum, ComplexPlane& out, double wavelength, double z,
                                 double pitch, const Pupil* pupil, BandLimit bandLimit,
                                 TransferSampling sampling) {
    CheckPhysics(wavelength, z, pitch, pupil);
    HOLO_CHECK(spectrum.width >= 1 && spectrum.height >= 1);
    TransferSpec spec{wavelength,      z,
                      pitch,           spectrum.width,
                      spectrum.height, pupil ? std::optional<Pupil>(*pupil) : std::nullopt,
                      bandLimit,       sampling};
    auto plans = GetPlans(spectrum.width, spectrum.height);
    auto transfer = GetTransfer(spec);
    if (&out != &spectrum && (out.width != spectrum.width || out.height != spectrum.height)) {
        out = ComplexPlane(spectrum.width, spectrum.height);
    }
    Multiply(out.data.data(), spectrum.data.data(), transfer->values, spectrum.size());
    plans->Backward(out.data.data());
    std::lock_guard<std::mutex> guard(mutex_);
    ++stats_.propagations;
}

void AsmPropagator::PropagateInPlace(ComplexPlane& field, double wavelength, double z, double pitch,
                                     const Pupil* pupil, BandLimit bandLimit, TransferSampling sampling) {
    CheckPhysics(wavelength, z, pitch, pupil);
    Forward(field);
    FromSpectrum(field, field, wavelength, z, pitch, pupil, bandLimit, sampling);
}

ComplexPlane AsmPropagator::Propagate(const ComplexPlane& in, double wavelength, double z, double pitch,
                                      Padding padding, int outWidth, int outHeight, const Pupil* pupil,
                                      BandLimit bandLimit) {
    CheckPhysics(wavelength, z, pitch, pupil);
    PaddedLayout layout =
        ChoosePaddedLayout(in.width, in.height, outWidth, outHeight, wavelength, std::abs(z), pitch, padding);
    ComplexPlane grid(layout.gridWidth, layout.gridHeight);
    EmbedWindow(in, grid, layout.inX, layout.inY);
    PropagateInPlace(grid, wavelength, z, pitch, pupil, bandLimit, SamplingFor(padding));
    return CropWindow(grid, layout.outX, layout.outY, outWidth, outHeight);
}

void AsmPropagator::AccumulateSpectrum(const ComplexPlane& spectrum, ComplexPlane& sum, double wavelength,
                                       double z, double pitch, TransferSampling sampling, bool first) {
    CheckPhysics(wavelength, z, pitch, nullptr);
    HOLO_CHECK(spectrum.width >= 1 && spectrum.height >= 1 && &sum != &spectrum);
    TransferSpec spec{wavelength, z, pitch, spectrum.width, spectrum.height, std::nullopt, BandLimit::Matsushima,
                      sampling};
    auto transfer = GetTransfer(spec);
    if (first) {
        if (sum.width != spectrum.width || sum.height != spectrum.height)
            sum = ComplexPlane(spectrum.width, spectrum.height);
        Multiply(sum.data.data(), spectrum.data.data(), transfer->values, spectrum.size());
        return;
    }
    HOLO_CHECK(sum.width == spectrum.width && sum.height == spectrum.height);
    auto* o = reinterpret_cast<float*>(sum.data.data());
    auto* in = reinterpret_cast<const float*>(spectrum.data.data());
    auto* t = reinterpret_cast<const float*>(transfer->values);
    auto chunk = [&](std::size_t begin, std::size_t end) {
        for (std::size_t n = 2 * begin; n < 2 * end; n += 2) {
            const float re = in[n] * t[n] - in[n + 1] * t[n + 1], im = in[n] * t[n + 1] + in[n + 1] * t[n];
            o[n] += re;
            o[n + 1] += im;
        }
    };
    ForChunks(spectrum.size(), chunk);
}

void AsmPropagator::Backward(ComplexPlane& spectrum) {
    GetPlans(spectrum.width, spectrum.height)->Backward(spectrum.data.data());
    std::lock_guard<std::mutex> guard(mutex_);
    ++stats_.propagations;
}

AsmPropagator& SharedPropagator() {
    static AsmPropagator propagator;
    return propagator;
}

}  // namespace holo
