#version 460
// viewports:K's draw of its points from its views on the device (Scatterer::Viewports,
// scatter/viewport_math.h), on the views surface.comp made (dense: every view pixel a point, a
// miss a zero point) and shade.rgen shaded, still in the shading's buffers. Four passes of one
// shader (push constant `pass`), 64 invocations a group over a grid of groups:
//  0  one invocation per block of HOLO_VIEW_CDF_BLOCK pixels: ViewLuminance of each pixel (a hit
//     has a normal), summed in pixel order from 0 into cdf, the block's total into starts;
//  1  one invocation: the blocks' totals turned into their starts in block order, the total
//     after the last (starts[blocks]), and the drawn points' count (0 where it is not positive);
//  2  one invocation per pixel: its entry moved by its block's start (start + sum);
//  3  one invocation per sample s: u = UnitDoubleOf of its ViewportSample bits, the first pixel q
//     whose entry exceeds u times the total (std::upper_bound; the last pixel where none does),
//     a copy of q's point with ViewSampleWeight, and q's radiance (no shadow rays of its own).
// The host's order of every addition: the same bits.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#include "holo/util/random_math.h"
#include "holo/scatter/viewport_math.h"
#include "holo/gpu/gpu_rays.h"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Frame { GpuViewDrawFrame frame; };
layout(std430, set = 0, binding = 1) readonly buffer Views { GpuShadePoint views[]; };
layout(std430, set = 0, binding = 2) readonly buffer ViewRadiance { GpuShadeResult viewRadiance[]; };
layout(std430, set = 0, binding = 3) buffer Cdf { double cdf[]; };
layout(std430, set = 0, binding = 4) buffer Starts { double starts[]; };  // blocks + 1
layout(std430, set = 0, binding = 5) writeonly buffer Drawn { GpuShadePoint drawn[]; };
layout(std430, set = 0, binding = 6) writeonly buffer DrawnRadiance { GpuShadeResult drawnRadiance[]; };
// The drawn points' count: the samples, or 0 without light in any view (no point, as on the host).
layout(std430, set = 0, binding = 7) writeonly buffer DrawnCount { uint drawnCount; };

layout(push_constant) uniform Push { uint pass; } pc;

void main() {
    const uint i = gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * 64u) + gl_GlobalInvocationID.x;
    if (pc.pass == 0u) {
        if (i >= frame.blocks) return;
        const uint first = i * uint(HOLO_VIEW_CDF_BLOCK);
        const uint end = min(frame.pixels, first + uint(HOLO_VIEW_CDF_BLOCK));
        double sum = 0.0;
        for (uint q = first; q < end; ++q) {
            const bool hit = ViewHit(views[q].normal[0], views[q].normal[1], views[q].normal[2]);
            sum += ViewLuminance(hit, viewRadiance[q].radiance[0], viewRadiance[q].radiance[1],
                                 viewRadiance[q].radiance[2]);
            cdf[q] = sum;
        }
        starts[i] = sum;
    } else if (pc.pass == 1u) {
        if (i != 0u) return;
        double total = 0.0;
        for (uint b = 0u; b < frame.blocks; ++b) {
            const double sum = starts[b];
            starts[b] = total;
            total += sum;
        }
        starts[frame.blocks] = total;
        drawnCount = total > 0.0 ? frame.samples : 0u;
    } else if (pc.pass == 2u) {
        if (i >= frame.pixels) return;
        cdf[i] = starts[i / uint(HOLO_VIEW_CDF_BLOCK)] + cdf[i];
    } else {
        const double total = starts[frame.blocks];
        if (i >= frame.samples || !(total > 0.0)) return;
        const double target =
            UnitDoubleOf(RandomIndexBits(frame.frameKey, uint64_t(i), uint64_t(HOLO_PURPOSE_VIEWPORT_SAMPLE))) * total;
        uint lo = 0u, hi = frame.pixels;  // std::upper_bound
        while (lo < hi) {
            const uint mid = lo + (hi - lo) / 2u;
            if (target < cdf[mid])
                hi = mid;
            else
                lo = mid + 1u;
        }
        const uint q = min(frame.pixels - 1u, lo);
        const double luminance = cdf[q] - (q > 0u ? cdf[q - 1u] : 0.0);
        GpuShadePoint point = views[q];
        point.weight = ViewSampleWeight(total, uint64_t(frame.pixels), luminance);
        drawn[i] = point;
        GpuShadeResult result = viewRadiance[q];
        result.rays = 0u;
        drawnRadiance[i] = result;
    }
}
