#version 460
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
// The exclusive prefix sum of the splat's per-bin disk counts (prepare.comp pass 0), in three
// passes of 2048-value blocks (256 invocations, 8 values each), for up to 2048 blocks (4 Mi
// bins; the backend checks): bin b's disks are tileDisks[offsets[b] .. offsets[b + 1]).
//  0  each block's values scanned within the block into offsets, its sum into blocks[g];
//  1  one workgroup scans the block sums in place, their total into blocks[blockCount];
//  2  each block's offsets moved by its block's start, copied to the binning's cursors, and
//     the total written after the last bin (offsets[count]); every offset no larger than
//     `capacity` (the bins' buffer), so that a frame whose bins outgrow it reads and writes
//     inside it (the joined preparation, vulkan_frame.cpp: its host sees the whole total and
//     records the frame again with the buffer grown).
// The sums are 64-bit and the total is also kept whole (blocks[blockCount]): the offsets are
// 32-bit, so the host refuses a frame whose total does not fit (vulkan_frame.cpp).
layout(local_size_x = 256) in;

layout(std430, set = 0, binding = 0) readonly buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 1) buffer Offsets { uint offsets[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Cursor { uint cursor[]; };
layout(std430, set = 0, binding = 3) buffer Blocks { uint64_t blocks[]; };

layout(push_constant) uniform Push {
    uint count;     // bins
    uint pass;
    uint capacity;  // the bins' buffer, in indices (0xFFFFFFFF: no bound)
} pc;

const uint kPerThread = 8u, kBlock = 256u * kPerThread;
shared uint64_t sums[256];

// Exclusive scan of the 256 threads' totals (Hillis-Steele on shared memory); returns this
// thread's start and leaves the block's total in `total`.
uint64_t ScanThreads(uint64_t value, out uint64_t total) {
    const uint t = gl_LocalInvocationID.x;
    sums[t] = value;
    barrier();
    for (uint step = 1u; step < 256u; step <<= 1u) {
        const uint64_t add = t >= step ? sums[t - step] : 0ul;
        barrier();
        sums[t] += add;
        barrier();
    }
    total = sums[255];
    return sums[t] - value;
}

void main() {
    const uint t = gl_LocalInvocationID.x, g = gl_WorkGroupID.x;
    const uint blockCount = (pc.count + kBlock - 1u) / kBlock;
    if (pc.pass == 2u) {
        const uint64_t start = blocks[g], capacity = uint64_t(pc.capacity);
        for (uint k = 0u; k < kPerThread; ++k) {
            const uint e = g * kBlock + t * kPerThread + k;
            if (e < pc.count) {
                const uint offset = uint(min(uint64_t(offsets[e]) + start, capacity));
                offsets[e] = offset;
                cursor[e] = offset;
            }
        }
        if (g == 0u && t == 0u) offsets[pc.count] = uint(min(blocks[blockCount], capacity));
        return;
    }
    // Pass 0 scans this block of counts into offsets; pass 1 the block sums in place.
    const uint n = pc.pass == 0u ? pc.count : blockCount;
    const uint first = (pc.pass == 0u ? g * kBlock : 0u) + t * kPerThread;
    uint64_t values[kPerThread];
    uint64_t sum = 0ul;
    for (uint k = 0u; k < kPerThread; ++k) {
        const uint e = first + k;
        values[k] = e < n ? (pc.pass == 0u ? uint64_t(counts[e]) : blocks[e]) : 0ul;
        sum += values[k];
    }
    uint64_t total;
    uint64_t running = ScanThreads(sum, total);
    for (uint k = 0u; k < kPerThread; ++k) {
        const uint e = first + k;
        if (e < n) {
            if (pc.pass == 0u)
                offsets[e] = uint(running);
            else
                blocks[e] = running;
        }
        running += values[k];
    }
    if (t == 0u) {
        if (pc.pass == 0u)
            blocks[g] = total;
        else
            blocks[blockCount] = total;
    }
}
