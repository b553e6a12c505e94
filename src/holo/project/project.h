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
#include "holo/scatter/scene_points.h"
#include "holo/scene/camera.h"

namespace holo {

// Eq. 4: t = clamp((d - d_near) / (d_far - d_near), 0, 1), d' = d_min + (d_max - d_min) S(t),
// S(t) = t^2 (3 - 2 t).
inline double RemapDepth(double depth, double dNear, double dFar, double dMin, double dMax) {
    double t = (depth - dNear) / (dFar - dNear);
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    double s = t * t * (3.0 - 2.0 * t);
    return dMin * (1.0 - s) + dMax * s;  // = d_min + (d_max - d_min) S, exact at both ends
}

// DESIGN.md "Units and coordinates": a point with remapped depth d' sits at z = z_w - d' in
// hologram space (the z of `holo points` PLY files).
inline double HologramZ(double wrpDistance, double depth) { return wrpDistance - depth; }

// The points of one frame, every array indexed alike: scene-space points (with their
// shading), their hologram-space form, the disk radius, and the camera they were made with
// (the occlusion stage casts rays from `scene` positions towards the circle of confusion).
struct FramePoints {
    int frame = 0;
    Camera camera;
    ScenePoints scene;
    HologramPoints hologram;         // x, y (metres), depth d', amplitude, phase, channel
    PointArray<double> diskRadius;  // Eq. 5, metres on the WRP: r d' tan(theta_max(channel))

    std::size_t size() const { return hologram.size(); }
};

// Assigns channels (Eq. 2-3, xi = hash(point index, seed, frame)), amplitudes, phases
// (render.point_phase) and projects (Eq. 4, 5): fills frame.hologram and frame.diskRadius
// from frame.scene, which must be shaded.
void AssignAndProject(FramePoints& frame, const RunOptions& options);

}  // namespace holo
