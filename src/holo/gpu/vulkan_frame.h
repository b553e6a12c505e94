// The Vulkan frame backend (render.backend = "vulkan", docs/gpu.md): the frame renderer's
// splat, propagate and encode stages on a Vulkan device.
//  - splat: the host prepares every point with the CPU's PrepareDisk (splat/psf.h: centre,
//    radius, base phase, phase series or exact form, amplitude terms, segment mask) and bins
//    the disks into 16 x 16 tiles in point order; shaders/splat.comp runs one workgroup per
//    tile and channel and evaluates psf.h's per-row and per-fragment formulas (no atomics);
//  - propagate: VkFFT forward, the band-limited ASM transfer function (built once by the CPU's
//    BuildTransferFunction, in double, and kept on the device), VkFFT inverse;
//  - encode: shaders/encode.comp (FastArg, PhaseBin, the LUT tables) on the SLM window;
//    double-phase coding reads the fields back and runs on the host.
// One command buffer per frame, submitted by Encode(); GPU timestamps per stage go into the
// frame's stats (gpu_splat, gpu_propagate, gpu_encode, gpu_total) with the device's name.
// Buffers are made at construction and grow only when a frame has more points than any before.
#pragma once

#include "holo/pipeline/frame_backend.h"

// MakeVulkanFrameBackend is declared in pipeline/frame_backend.h.
