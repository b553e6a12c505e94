// The SLM-plane field of one channel of a hologram-space point cloud, as `holo field` and the
// Python module's point_field compute it (DESIGN.md "Command-line contract"): the recording
// planes that hologram.wrp chooses for these points, then splat and propagation to the SLM;
// or, unpropagated, the field on the paper's plane z = z_w cut to the SLM's window. No
// occlusion. Runs on render.backend.
#pragma once

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/util/aligned.h"
#include "holo/util/stats.h"

namespace holo {

// The field of the points of `channel` (W x H of the SLM); stage times and counters into stats.
ComplexPlane PointCloudField(const HologramPoints& points, int channel, const RunOptions& options, bool propagate,
                             Stats* stats = nullptr);

// The memory the field needs (EstimateFieldBytes plus `extraBytes`), refused up front by
// CheckMemoryNeed with the message that names the SLM size and the WRP grid.
void CheckFieldMemory(const RunOptions& options, double extraBytes = 0.0);

}  // namespace holo
