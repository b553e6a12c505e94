#include "holo/batch/camera_path.h"

#include <algorithm>
#include <cmath>

#include "holo/util/error.h"

namespace holo {

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

Vec3 Lerp(Vec3 a, Vec3 b, double t) { return a + t * (b - a); }

// Uniform Catmull-Rom between p1 and p2 (t in [0, 1]), p0 and p3 the neighbours.
Vec3 CatmullRom(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3, double t) {
    const double t2 = t * t, t3 = t2 * t;
    return 0.5 * ((2.0 * p1) + t * (p2 - p0) + t2 * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) +
                  t3 * (3.0 * p1 - p0 - 3.0 * p2 + p3));
}

std::optional<double> LerpFov(const CameraKey& a, const CameraKey& b, double t) {
    if (!a.fovY && !b.fovY) return std::nullopt;
    const double fa = a.fovY.value_or(*b.fovY), fb = b.fovY.value_or(*a.fovY);
    return fa + t * (fb - fa);
}

}  // namespace

ViewCamera OrbitView(const Orbit& orbit, int k) {
    HOLO_CHECK(orbit.count >= 1);
    const double azimuth = (orbit.startAngle + (orbit.endAngle - orbit.startAngle) * k / orbit.count) * kDegree;
    const double elevation = orbit.elevation * kDegree;
    ViewCamera view;
    view.position = orbit.center + orbit.radius * Vec3(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                                       std::cos(elevation) * std::cos(azimuth));
    view.target = orbit.center;
    view.up = orbit.up;
    return view;
}

ViewCamera SampleCameraPath(const std::vector<CameraKey>& keys, PathInterpolation interpolation, double time) {
    HOLO_CHECK(!keys.empty());
    auto view = [](const CameraKey& key) { return ViewCamera{key.position, key.target, key.up, key.fovY}; };
    if (keys.size() == 1 || time <= keys.front().time) return view(keys.front());
    if (time >= keys.back().time) return view(keys.back());
    std::size_t i = 0;
    while (i + 2 < keys.size() && time >= keys[i + 1].time) ++i;
    const CameraKey& a = keys[i];
    const CameraKey& b = keys[i + 1];
    const double span = b.time - a.time;
    const double t = span > 0 ? std::clamp((time - a.time) / span, 0.0, 1.0) : 0.0;
    ViewCamera out;
    if (interpolation == PathInterpolation::Linear) {
        out.position = Lerp(a.position, b.position, t);
        out.target = Lerp(a.target, b.target, t);
    } else {
        const CameraKey& before = keys[i == 0 ? 0 : i - 1];
        const CameraKey& after = keys[std::min(i + 2, keys.size() - 1)];
        out.position = CatmullRom(before.position, a.position, b.position, after.position, t);
        out.target = CatmullRom(before.target, a.target, b.target, after.target, t);
    }
    out.up = Lerp(a.up, b.up, t);
    out.fovY = LerpFov(a, b, t);
    return out;
}

}  // namespace holo
