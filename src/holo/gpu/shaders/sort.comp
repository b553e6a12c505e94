#version 460
// Puts each splat bin's point indices back in point order (prepare.comp pass 1 writes them by
// atomics, in no particular order), so that every pixel adds its disks in the order the CPU's
// tile kernel does: one workgroup per bin (tile, plane slot), as the splat is dispatched. A
// bitonic network in its "flip" form, every comparator ascending, so that a bin of any length n
// sorts as if padded to a power of two with +infinity (a comparator whose upper index is
// >= n never swaps); in shared memory up to kShared indices, in place in the buffer beyond.
layout(local_size_x = 256) in;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { uint offsets[]; };
layout(std430, set = 0, binding = 1) coherent buffer TileDisks { uint tileDisks[]; };

layout(push_constant) uniform Push { uint tileCount; } pc;

const uint kShared = 4096u;
shared uint keys[kShared];

// One pass of the network: comparator c of this step orders (a, b); k is the size of the
// sequences being merged, j the comparators' distance (j = k / 2 with flip: b = the mirror of a).
void Comparator(uint c, uint k, uint j, bool flip, out uint a, out uint b) {
    const uint group = c / j, offset = c % j;
    a = group * 2u * j + offset;
    b = flip ? group * 2u * j + 2u * j - 1u - offset : a + j;
}

#define HOLO_SORT(STORE, BASE)                                                      \
    for (uint k = 2u; k < 2u * n; k <<= 1u) {                                       \
        for (uint j = k >> 1u; j >= 1u; j >>= 1u) {                                 \
            const bool flip = j == (k >> 1u);                                       \
            for (uint c = gl_LocalInvocationID.x; c < pairs; c += 256u) {            \
                uint a, b;                                                          \
                Comparator(c, k, j, flip, a, b);                                    \
                if (b < n) {                                                        \
                    const uint x = STORE[BASE + a], y = STORE[BASE + b];            \
                    if (y < x) {                                                    \
                        STORE[BASE + a] = y;                                        \
                        STORE[BASE + b] = x;                                        \
                    }                                                               \
                }                                                                   \
            }                                                                       \
            memoryBarrierBuffer();                                                  \
            memoryBarrierShared();                                                  \
            barrier();                                                              \
        }                                                                           \
    }

void main() {
    const uint bin = gl_WorkGroupID.y * pc.tileCount + gl_WorkGroupID.x;
    const uint first = offsets[bin], n = offsets[bin + 1u] - first;
    if (n < 2u) return;
    uint padded = 1u;
    while (padded < n) padded <<= 1u;
    const uint pairs = padded >> 1u;
    if (n <= kShared) {
        for (uint e = gl_LocalInvocationID.x; e < n; e += 256u) keys[e] = tileDisks[first + e];
        barrier();
        HOLO_SORT(keys, 0u)
        for (uint e = gl_LocalInvocationID.x; e < n; e += 256u) tileDisks[first + e] = keys[e];
        return;
    }
    HOLO_SORT(tileDisks, first)
}
