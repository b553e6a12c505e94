// Cache-line aligned storage for the planes that SIMD kernels and FFTW read and write.
#pragma once

#include <atomic>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace holo {

inline constexpr std::size_t kHugePage = std::size_t(2) << 20;
inline constexpr std::size_t kHugeAllocation = std::size_t(4) << 20;
// madvise(MADV_HUGEPAGE) where the platform has it; a no-op otherwise.
inline void AdviseHugePages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    ::madvise(p, bytes, MADV_HUGEPAGE);
#else
    (void)p, (void)bytes;
#endif
}

// Where a staggered huge allocation starts inside its first 2 MiB page: 64-byte steps through
// the first 4 KiB, seven lines further for each allocation (7 and 64 share no factor, so 64
// allocations in a row all start on different cache sets).
inline std::size_t NextHugeStagger() {
    static std::atomic<unsigned> count{0};
    return std::size_t(count.fetch_add(1, std::memory_order_relaxed) * 7u % 64u) * 64u;
}

// Staggered: arrays read and written side by side at the same index (a structure of arrays)
// must not all start at 2 MiB boundaries, where element i of every array falls in the same
// set of the L1 and L2 caches (one cache line in each of 21 arrays at once is more than the
// caches' ways; the raycast scatter ran 12% slower so, `BM_Scatter/raycast/1000000` 56.5 ->
// 63.8 ms). Each huge allocation then starts NextHugeStagger() bytes into its page.
template <typename T, std::size_t Alignment = 64, std::size_t HugeFrom = kHugeAllocation, bool Staggered = false>
struct AlignedAllocator {
    using value_type = T;
    template <typename U>
    struct rebind {
        using other = AlignedAllocator<U, Alignment, HugeFrom, Staggered>;
    };
    AlignedAllocator() = default;
    template <typename U>
    AlignedAllocator(const AlignedAllocator<U, Alignment, HugeFrom, Staggered>&) {}
    T* allocate(std::size_t n) {
        // No object exceeds half the address space (and the rounding below cannot overflow).
        if (n > (std::size_t(1) << 62) / sizeof(T)) throw std::bad_alloc();
        const std::size_t need = n * sizeof(T);
        if (need >= HugeFrom) {
            // Planes of megabytes (WRPs, FFT grids, transfer functions): 2 MiB pages where the
            // kernel offers them on request, 512 times fewer page faults on first touch and TLB
            // misses in the FFTs' strided passes. Advice only: without it they are 4 KiB pages.
            static_assert(!Staggered || Alignment <= 64, "staggered starts are 64-byte aligned");
            const std::size_t offset = Staggered ? NextHugeStagger() : 0;
            const std::size_t bytes = (need + offset + kHugePage - 1) / kHugePage * kHugePage;
            void* p = std::aligned_alloc(kHugePage, bytes);
            if (!p) throw std::bad_alloc();
            AdviseHugePages(p, bytes);
            return reinterpret_cast<T*>(static_cast<char*>(p) + offset);
        }
        std::size_t bytes = (need + Alignment - 1) / Alignment * Alignment;
        void* p = std::aligned_alloc(Alignment, bytes == 0 ? Alignment : bytes);
        if (!p) throw std::bad_alloc();
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t n) {
        // A staggered start lies less than a page past its allocation's 2 MiB boundary.
        if (Staggered && n * sizeof(T) >= HugeFrom)
            p = reinterpret_cast<T*>(reinterpret_cast<std::uintptr_t>(p) & ~std::uintptr_t(kHugePage - 1));
        std::free(p);
    }
    template <typename U>
    bool operator==(const AlignedAllocator<U, Alignment, HugeFrom, Staggered>&) const { return true; }
};

template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// The per-frame point arrays (ScenePoints, HologramPoints): 2 MiB pages from 256 KiB on
// (65536 floats), so that a first frame's fresh arrays fault in a few huge pages instead of
// thousands of 4 KiB ones (at 1e5 points, 29 arrays: about 3000 faults, some 25 ms on the
// 2-core VM); up to 1.75 MiB of an array's last page is unused, kept while the array lives.
// Staggered, as the arrays of a structure of arrays are walked side by side.
inline constexpr std::size_t kPointHugeFrom = std::size_t(256) << 10;
template <typename T>
using PointArray = std::vector<T, AlignedAllocator<T, 64, kPointHugeFrom, true>>;

using Complex = std::complex<float>;

// A complex plane, row-major: row j (counted downward, DESIGN.md pixel convention), column i.
// Interleaved complex64, the layout FFTW and NumPy's complex64 use.
struct ComplexPlane {
    int width = 0;
    int height = 0;
    AlignedVector<Complex> data;

    ComplexPlane() = default;
    ComplexPlane(int w, int h) : width(w), height(h), data(std::size_t(w) * std::size_t(h)) {}
    Complex& operator()(int i, int j) { return data[std::size_t(j) * width + i]; }
    const Complex& operator()(int i, int j) const { return data[std::size_t(j) * width + i]; }
    std::size_t size() const { return data.size(); }
};

// A real plane (intensity, phase, one image channel), row-major.
struct RealPlane {
    int width = 0;
    int height = 0;
    AlignedVector<float> data;

    RealPlane() = default;
    RealPlane(int w, int h, float value = 0.0f)
        : width(w), height(h), data(std::size_t(w) * std::size_t(h), value) {}
    float& operator()(int i, int j) { return data[std::size_t(j) * width + i]; }
    float operator()(int i, int j) const { return data[std::size_t(j) * width + i]; }
    std::size_t size() const { return data.size(); }
};

}  // namespace holo
