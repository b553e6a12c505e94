// Where `holo render`, the viewer and the library API get their points: the scene stages, or a
// hologram-space point cloud (`--input FILE.ply|builtin`).
#pragma once

#include <memory>
#include <string>

#include "holo/core/options.h"
#include "holo/pipeline/render.h"

namespace holo {

class PointPipeline;

// input empty: the scene of options.scene (the demo scene when no file is given).
PointSource MakePointSource(const RunOptions& options, const std::string& input);

// The points of a scene pipeline already built (scatter, shade, assign, project, occlusion);
// the batch renderer keeps the pipeline for its pinhole render too.
PointSource ScenePointSource(std::shared_ptr<const PointPipeline> pipeline);

// Refuses a run whose frame would not fit in memory, naming the bytes it needs.
void CheckMemory(const RunOptions& options);

// The one up-front memory check every command that allocates by size goes through: throws
// InputError "WHAT: needs about X GiB (N bytes), this machine has Y GiB" when `bytes` exceeds
// 80% of physical memory (or of HOLO_MEMORY_BYTES when set, for tests and shared machines).
// `what` names the key or flag that sets the size. `bytes` is a double so that no product of
// sizes can wrap.
void CheckMemoryNeed(double bytes, const std::string& what);

// Bytes for the commands other than render: the point pipeline of `holo points` (per point and
// the scene), a WRP grid with its propagation buffers (`holo field`), and a reconstruction of
// `frames` phase maps per channel at `focusPlanes` focus distances (`holo reconstruct`).
double EstimatePointBytes(const RunOptions& options);
double EstimateFieldBytes(const RunOptions& options);
double EstimateReconstructBytes(const RunOptions& options, std::size_t frames, std::size_t focusPlanes);

}  // namespace holo
