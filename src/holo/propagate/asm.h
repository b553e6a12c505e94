// Band-limited angular spectrum method (Matsushima and Shimobaba 2009), DESIGN.md
// "Propagation". docs/propagation.md states the conventions and the measured figures.
//
// Conventions (DESIGN.md "Units and coordinates"):
//  - Light travels towards +z; a diverging spherical wave is exp(+j k R). A field is the
//    superposition of plane waves exp(+j 2 pi (fx x + fy y)) with x = PixelX(i), y = PixelY(j);
//    so +fx is light travelling towards +x, +fy towards +y (up, i.e. towards smaller rows j).
//  - Propagating by z multiplies the angular spectrum by exp(+j 2 pi z sqrt(1/lambda^2 - fx^2 - fy^2));
//    z < 0 propagates backwards (WRP -> SLM is z = -z_w).
//  - PropagateInPlace is a circular convolution on the field's own grid: output pixel (i, j)
//    sits where input pixel (i, j) sits. Propagate() adds the zero padding for a linear one.
#pragma once

#include <tbb/task_arena.h>

#include <complex>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/propagate/fft.h"
#include "holo/util/aligned.h"

namespace holo {

// A circular aperture in the Fourier plane: it passes the plane waves with
// (fx / fMax - cx)^2 + (fy / fMax - cy)^2 <= radius^2, fMax = 1 / (2 p) the largest spatial
// frequency of the grid (sin(theta_max) / lambda). So (0, 0, 1) passes the whole circular band,
// (0.7, 0, 0.3) is an eye towards +x at the edge of the viewing zone. Multiplies the transfer
// function.
struct Pupil {
    double cx = 0.0;
    double cy = 0.0;
    double radius = 1.0;
    bool operator==(const Pupil&) const = default;
};

// Whether a plane wave of spatial frequency (fx, fy) (cycles per metre) passes `pupil` on a grid
// of pitch `pitch`.
inline bool PupilPasses(const Pupil& pupil, double fx, double fy, double pitch) {
    double fMax = 0.5 / pitch;
    double u = fx / fMax - pupil.cx, v = fy / fMax - pupil.cy;
    return u * u + v * v <= pupil.radius * pupil.radius;
}

enum class BandLimit {
    Matsushima,  // |fx| <= u_lim, |fy| <= v_lim (the default; DESIGN.md)
    Off,         // the plain angular spectrum method, for comparison in tests
};

// How the transfer function on an n-point FFT grid is obtained (docs/propagation.md "Accuracy").
// The pass band ends hard at the grid's Nyquist frequency, so the band-limited kernel has tails
// that decay slowly (about 1 / (distance past the geometric cone)); on a grid of period n they
// wrap around onto the output.
enum class TransferSampling {
    Grid,     // H at the grid's own bins: the kernel periodised with period n, tails and all
    Refined,  // the grid's DFT of the kernel of a kTransferRefinement times finer frequency
              // sampling, cut to the signed offsets |d| < n/2: a circular convolution is then a
              // linear one with the (nearly converged) kernel for every offset |d| < n/2
};
// Refined's frequency oversampling: 2 leaves 4e-4 of the converged answer on the tests' setups,
// at three inverse and one forward FFT per transfer function built (cached, in memory and on
// disk).
inline constexpr int kTransferRefinement = 2;

// The sampling that goes with a padding: Padding::Linear sizes the grid for Refined.
inline TransferSampling SamplingFor(Padding padding) {
    return padding == Padding::Linear ? TransferSampling::Refined : TransferSampling::Grid;
}

// What defines a transfer function on an nx x ny FFT grid.
struct TransferSpec {
    double wavelength = 0.0;  // metres
    double z = 0.0;           // metres, may be negative
    double pitch = 0.0;       // metres, same in x and y
    int nx = 0, ny = 0;       // FFT grid size
    std::optional<Pupil> pupil;
    BandLimit bandLimit = BandLimit::Matsushima;
    TransferSampling sampling = TransferSampling::Grid;
    bool operator==(const TransferSpec&) const = default;
};

// Spatial frequency (cycles per metre) of FFT bin k on an n-point grid of pitch p: k / (n p) for
// k < n/2 (rounded up), (k - n) / (n p) above. The even-n Nyquist bin is -1 / (2p).
inline double BinFrequency(int k, int n, double pitch) {
    int signedK = 2 * k < n ? k : k - n;
    return double(signedK) / (double(n) * pitch);
}

// Matsushima and Shimobaba's band limit for one axis: 1 / (lambda sqrt((2 df z)^2 + 1)), df
// the grid's frequency spacing 1 / (n p). See asm.cpp for the derivation.
double BandLimitFrequency(double wavelength, double z, double frequencySpacing);

// The transfer function at spatial frequency (fx, fy): exp(+j 2 pi z w), w = sqrt(1/lambda^2 -
// fx^2 - fy^2); zero for evanescent waves, outside the band limit and outside the pupil.
// `uLimit`, `vLimit` from BandLimitFrequency (infinite for BandLimit::Off). Double precision:
// z w reaches 1e4 cycles, so the phase is reduced to a fraction of a cycle before the sine.
std::complex<double> TransferValue(double fx, double fy, double wavelength, double z, double pitch,
                                   double uLimit, double vLimit, const Pupil* pupil);

// The cached transfer function of `spec`: TransferValue on every bin of the nx x ny grid
// (row ky, column kx, FFTW's order; the row frequency is -fy since rows count downward), the
// inverse transform's 1/(nx ny) folded in, rounded to float (TransferSampling::Grid, whatever
// spec.sampling says). Vectorised and parallel (transfer_fill.h); used by AsmPropagator and by
// the Vulkan backend, which uploads it once.
void BuildTransferFunction(const TransferSpec& spec, Complex* values);

// Guard band of Padding::Guard, in pixels: ceil(|z| tan(theta_max) / p) with
// sin(theta_max) = lambda / (2p): how far the widest plane wave the grid carries moves sideways.
int GuardPixels(double wavelength, double z, double pitch);

// Where the input and output windows sit inside the zero-padded FFT grid of Propagate().
//  - Padding::Guard: grid = max(in, out) + 2 GuardPixels on each axis; Padding::Double:
//    grid = 2 max(in, out); Padding::Linear: grid = in + out - 1, the smallest on which every
//    offset between an input and an output pixel is below half the grid (with
//    TransferSampling::Refined the output window is then a linear convolution); all rounded up
//    by FftFriendlySize.
//  - The input sits at (inX, inY), as centred as the grid allows; the output window at
//    (outX, outY) = (inX + (inW - outW) / 2, inY + (inH - outH) / 2). When in and out sizes
//    differ by an even number of pixels the pixel centres of both coincide exactly with the
//    centred PlaneGeometry of each, x = (i - (W-1)/2) p. When the difference is odd no integer
//    offset can do that: the division rounds down, and the output window's centre sits half a
//    pixel towards -x (for columns) and towards +y (for rows, which count downward) of the axis.
struct PaddedLayout {
    int gridWidth = 0, gridHeight = 0;
    int inX = 0, inY = 0;
    int outX = 0, outY = 0;
};
PaddedLayout ChoosePaddedLayout(int inWidth, int inHeight, int outWidth, int outHeight, double wavelength,
                                double maxAbsZ, double pitch, Padding padding);

// Copies `in` into `grid` (already sized) at (x0, y0) and zeroes the rest of `grid`.
void EmbedWindow(const ComplexPlane& in, ComplexPlane& grid, int x0, int y0);
// The width x height window of `grid` at (x0, y0).
ComplexPlane CropWindow(const ComplexPlane& grid, int x0, int y0, int width, int height);

// Counters, for tests and --stats.
struct AsmStats {
    FftPlanStats fft;
    int64_t transfersBuilt = 0;   // transfer functions computed
    int64_t transfersLoaded = 0;  // read from the disk cache (transfer_cache.h) instead
    int64_t transfersSaved = 0;   // written to the disk cache
    int64_t transfersReused = 0;  // in-memory cache hits
    int64_t transfersEvicted = 0;
    int64_t propagations = 0;  // inverse transforms done
};

struct AsmSettings {
    std::string cacheDir;  // wisdom and transfer files, resolved by ResolveCacheDirectory
    int threads = 0;       // FFTW threads and the multiply's TBB concurrency; 0: all cores
    // Least recently used go first. 2 GiB: hologram.wrp's planes need one transfer function per
    // plane and channel (84 MB each at 1920 x 1080 with the linear padding).
    std::size_t transferCacheBytes = std::size_t(2048) << 20;
    FftPlanner planner = FftPlanner::Estimate;  // fft.h: Estimate keeps output bytes fixed
    // Refined transfer functions on disk (transfer_cache.h), least recently used beyond this
    // removed; 0: none kept.
    std::size_t transferDiskBytes = std::size_t(1) << 30;

    static AsmSettings From(const PropagateOptions& options, int threads) {
        AsmSettings settings{options.cacheDir, threads};
        settings.planner = options.fftPlanner;
        return settings;
    }
};

// Propagation by the band-limited ASM with cached FFTW plans and transfer functions, keyed by
// (lambda, z, nx, ny, pitch, pupil, band limit, sampling). Each transfer function has the 1/(nx ny)
// normalisation and the band limit folded in, so a propagation is one forward FFT, one complex
// multiply and one inverse FFT. Thread-safe: several threads may propagate at once.
class AsmPropagator {
  public:
    explicit AsmPropagator(AsmSettings settings = {});
    ~AsmPropagator();
    AsmPropagator(const AsmPropagator&) = delete;
    AsmPropagator& operator=(const AsmPropagator&) = delete;

    // Replaces the settings; drops the cached plans when the thread count or cache directory
    // changes. Not to be called while another thread propagates with this propagator.
    void Configure(AsmSettings settings);

    // Propagates `field` by z on its own grid (circular convolution: the caller provides the
    // zero padding, e.g. the WRP's guard band).
    void PropagateInPlace(ComplexPlane& field, double wavelength, double z, double pitch,
                          const Pupil* pupil = nullptr, BandLimit bandLimit = BandLimit::Matsushima,
                          TransferSampling sampling = TransferSampling::Grid);

    // Linear-convolution propagation: embeds `in` centred in a zero-padded grid
    // (ChoosePaddedLayout), propagates (with SamplingFor(padding)), and returns the centred
    // outWidth x outHeight window.
    ComplexPlane Propagate(const ComplexPlane& in, double wavelength, double z, double pitch, Padding padding,
                           int outWidth, int outHeight, const Pupil* pupil = nullptr,
                           BandLimit bandLimit = BandLimit::Matsushima);

    // The two halves of PropagateInPlace, to propagate one field to several distances with one
    // forward transform: Forward() turns a field into its (unnormalised) spectrum in place;
    // FromSpectrum() writes into `out` (resized to the spectrum's grid) the field at z.
    void Forward(ComplexPlane& field);
    void FromSpectrum(const ComplexPlane& spectrum, ComplexPlane& out, double wavelength, double z,
                      double pitch, const Pupil* pupil = nullptr,
                      BandLimit bandLimit = BandLimit::Matsushima,
                      TransferSampling sampling = TransferSampling::Grid);

    // Several fields to one plane (recording planes, docs/propagation.md "Recording planes"):
    // sum = H(z) spectrum when `first` (sum resized to the spectrum's grid), else sum += H(z)
    // spectrum; Backward() then turns the summed spectrum into the field in place. One inverse
    // transform for any number of planes.
    void AccumulateSpectrum(const ComplexPlane& spectrum, ComplexPlane& sum, double wavelength, double z,
                            double pitch, TransferSampling sampling, bool first);
    void Backward(ComplexPlane& spectrum);

    // Copies the transfer function this propagator multiplies by for `spec` (spec.nx spec.ny
    // values, either sampling) into `values`: from its cache, the disk's for Refined, or built.
    // For a backend that applies it elsewhere (the Vulkan backend uploads it).
    void CopyTransfer(const TransferSpec& spec, Complex* values);

    AsmStats Stats() const;
    void ClearCache();  // drops plans and transfer functions (the wisdom stays)
    std::string CacheDirectory() const;
    std::string WisdomPath() const;
    int Threads() const { return threads_; }

  private:
    struct Transfer;
    std::shared_ptr<const Transfer> GetTransfer(const TransferSpec& spec);
    // Builds (or, for Refined, reads from the disk cache) the values of `spec`.
    void MakeTransfer(const TransferSpec& spec, Complex* values);
    void BuildRefinedTransfer(const TransferSpec& spec, const FftPlanPair& plans, Complex* values);
    std::shared_ptr<const FftPlanPair> GetPlans(int nx, int ny);
    void Multiply(Complex* out, const Complex* in, const Complex* transfer, std::size_t n);
    // chunk(begin, end) over [0, n) in blocks, on the propagator's arena when threaded.
    template <class Chunk>
    void ForChunks(std::size_t n, Chunk&& chunk);

    int threads_ = 1;
    std::size_t transferCacheBytes_ = 0;
    std::size_t transferDiskBytes_ = 0;
    std::unique_ptr<FftPlanCache> plans_;
    std::unique_ptr<tbb::task_arena> arena_;

    mutable std::mutex mutex_;  // guards transfers_, stats_, useClock_
    struct TransferEntry {
        TransferSpec spec;
        std::shared_ptr<const Transfer> transfer;
        uint64_t lastUse = 0;
    };
    std::vector<TransferEntry> transfers_;
    std::size_t transferBytes_ = 0;
    uint64_t useClock_ = 0;
    AsmStats stats_;
};

// The process's propagator, made on first use with AsmSettings{} (cache directory from
// $HOLO_CACHE_DIR or $HOME, all cores). Call Configure() on it once at start-up to apply the
// run's options.
AsmPropagator& SharedPropagator();

}  // namespace holo
