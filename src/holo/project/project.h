// Projection to hologram space (paper 3.3, DESIGN.md "Units and coordinates" and "The optics
// in formulas"): pinhole NDC from the projection centre, x = x_ndc W p / 2 and
// y = y_ndc H p / 2 in metres, the depth remap of Eq. 4 from view-space depth, and the disk
// radius of Eq. 5 for each point's channel.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/project/assign_math.h"
#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"

namespace holo {

// RemapDepth (Eq. 4), HologramZ and DiskRadius (Eq. 5): assign_math.h.

// The points of one frame, every array indexed alike: scene-space points (with their
// shading), their hologram-space form, the disk radius, and the camera they were made with
// (the occlusion stage casts rays from `scene` positions towards the circle of confusion).
struct FramePoints {
    int frame = 0;
    Camera camera;
    ScenePoints scene;
    HologramPoints hologram;         // x, y (metres), depth d', amplitude, phase, channel
    PointArray<double> diskRadius;  // Eq. 5, metres on the WRP: r d' tan(theta_max(channel))
    // Which projection on the device (DeviceRays::ShadeAndProject) left these points in the
    // device's buffers, 0 for none: the occlusion rays then read them there
    // (DeviceRays::FrameSegmentMasks). Whoever changes the points after it sets it to 0.
    uint64_t deviceCopy = 0;
    // The number of hologram points left on the device only (DeviceRays::ShadeAndProject
    // without hostPoints): `hologram` and `diskRadius` are then empty; 0 where the host has them.
    std::size_t deviceOnly = 0;
    // The projection's submission on the device is not yet waited for
    // (DeviceRays::ShadeAndProject's `later`): deviceOnly is then the points' bound (their count
    // on the device), and the frame's counts, checks and warnings wait for
    // PointPipeline::FinishFrame.
    bool projectionPending = false;

    std::size_t size() const { return hologram.size(); }
    // The frame's hologram points, wherever they are.
    std::size_t Count() const { return hologram.empty() ? deviceOnly : hologram.size(); }
};

// What AssignAndProject takes from the options for frame f, computed once per frame: the
// frame key of the Channel and Phase streams (RandomFrameKey(seed, f)), the modes, the SLM's
// half extent in metres, Eq. 4's ranges, r and tan(theta_max) per channel. The CPU's loop and
// the GPU's projection (DeviceRays::ShadeAndProject) read the same values.
struct ProjectConstants {
    uint64_t frame = 0, frameKey = 0;
    bool randomPhase = true, evenSplit = false;
    double halfWidth = 0, halfHeight = 0;
    double dNear = 0, dFar = 1, dMin = 0, dMax = 0;
    double radiusScale = 1;
    double tanThetaMax[kChannels] = {};
};
ProjectConstants ProjectConstantsOf(const RunOptions& options, int frame);

// Assigns channels (Eq. 2-3, xi = hash(point index, seed, frame)), amplitudes, phases
// (render.point_phase) and projects (Eq. 4, 5): fills frame.hologram and frame.diskRadius
// from frame.scene, which must be shaded.
void AssignAndProject(FramePoints& frame, const RunOptions& options);

}  // namespace holo
