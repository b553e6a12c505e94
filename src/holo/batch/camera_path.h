// Views of a batch job (docs/batch.md "Views"): an orbit around a centre, or a camera path of
// keyframes interpolated at the video frame rate. Plain functions over plain structs.
#pragma once

#include <optional>
#include <vector>

#include "holo/scene/vec3.h"

namespace holo {

struct ViewCamera {
    Vec3 position;
    Vec3 target;
    Vec3 up{0, 1, 0};
    std::optional<double> fovY;  // degrees; none: the base configuration's scene.fov_y
};

struct Orbit {
    Vec3 center;
    double radius = 1.0;
    double elevation = 0.0;     // degrees above the centre's horizontal plane
    double startAngle = 0.0;    // azimuth in degrees; 0 puts the camera on the centre's +z side
    double endAngle = 360.0;    // exclusive: views at start + k (end - start) / count
    int count = 1;
    Vec3 up{0, 1, 0};
};

// View k of `count`: on the circle of `radius` around `center` at `elevation`, looking at the
// centre. Azimuth a turns from +z towards +x: position = centre + radius (cos(e) sin(a), sin(e),
// cos(e) cos(a)).
ViewCamera OrbitView(const Orbit& orbit, int k);

enum class PathInterpolation { Linear, CatmullRom };

struct CameraKey {
    double time = 0.0;  // seconds
    Vec3 position;
    Vec3 target;
    Vec3 up{0, 1, 0};
    std::optional<double> fovY;
};

// The camera at `time` on keys sorted by time: before the first and after the last key the
// end keys hold. Linear interpolates position, target, up and field of view between the two
// keys around `time`; CatmullRom runs a uniform Catmull-Rom spline through position and target
// (the end keys repeated as outer control points), up and field of view linearly.
ViewCamera SampleCameraPath(const std::vector<CameraKey>& keys, PathInterpolation interpolation, double time);

}  // namespace holo
