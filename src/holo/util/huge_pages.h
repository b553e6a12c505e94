// Per-frame buffers of a megabyte or more on 2 MiB pages. On the 2-core VM a first touch of a
// 4 KiB page costs about 16 us of kernel time, a 2 MiB page about 0.35 us per 4 KiB (measured
// with a 64 MiB memset), so the first frame's fresh buffers dominated its extra time.
// AlignedAllocator (aligned.h) advises 2 MiB pages from kHugeAllocation bytes on; this reserves
// that much for a buffer of at least kHugeMinimum bytes so that it lands there too.
#pragma once

#include <algorithm>
#include <cstddef>

#include "holo/util/aligned.h"

namespace holo {

inline constexpr std::size_t kHugeMinimum = std::size_t(1) << 20;

// v.resize(n), with the capacity raised to kHugeAllocation bytes when n elements take
// kHugeMinimum bytes or more.
template <typename T>
void ResizeOnHugePages(AlignedVector<T>& v, std::size_t n) {
    if (n * sizeof(T) >= kHugeMinimum && v.capacity() * sizeof(T) < kHugeAllocation)
        v.reserve(std::max(n, (kHugeAllocation + sizeof(T) - 1) / sizeof(T)));
    v.resize(n);
}

}  // namespace holo
