// The Vulkan frame backend (render.backend = "vulkan", docs/gpu.md): the frame renderer's
// splat, propagate and encode stages on a Vulkan device.
//  - splat: every point is prepared by PrepareDiskAt (splat/disk_math.h: centre, radius,
//    signed depth to its recording plane, base phase, phase series or exact form, amplitude
//    terms, segment mask) and binned into 16 x 16 tiles per plane in point order: on a GPU
//    by shaders/prepare.comp, scan.comp and sort.comp from the uploaded points and masks,
//    on lavapipe and for the mesh splat by the host (docs/gpu.md "Preparation on the
//    device", HOLO_VULKAN_PREPARE); shaders/splat.comp runs one workgroup per tile and plane (K planes x 3 channels)
//    and evaluates psf.h's per-row and per-fragment formulas (no atomics), counting fragments;
//    with render.splat = "mesh" the same disks are drawn instead, 16 segment triangles each
//    from a mesh shader with additive blending (vulkan_mesh_splat.h);
//  - accumulate (refine): shaders/accumulate.comp adds the planes to a running sum;
//  - propagate: VkFFT forward on every plane (embedded in the larger grid first under the
//    linear padding, shaders/embed.comp), the band-limited ASM transfer functions (the CPU
//    propagator's own values, kept on the device), the planes' products summed
//    (shaders/sum.comp), VkFFT inverse per channel; nothing for K = 0;
//  - encode: shaders/encode.comp (FastArg, PhaseBin, the LUT tables) on the SLM window;
//    double-phase coding there too (each channel's peak amplitude, then DoublePhaseAt of
//    encode/double_phase_math.h): only the levels come back.
// One command buffer per frame, submitted by Submit() (or Encode()), which waits; GPU
// timestamps per stage go into the frame's stats (gpu_prepare, gpu_splat, gpu_propagate,
// gpu_encode, gpu_total) with the device's name. Buffers are made at the first frame for the chosen
// recording planes and grow only when a frame has more points than any before.
#pragma once

#include "holo/pipeline/frame_backend.h"

// MakeVulkanFrameBackend is declared in pipeline/frame_backend.h.
