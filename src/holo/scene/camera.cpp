#include "holo/scene/camera.h"

#include <algorithm>
#include <cmath>

#include "holo/util/error.h"
#include "holo/util/limits.h"

namespace holo {

Camera LookAtCamera(Vec3 position, Vec3 target, Vec3 up, double fovYDegrees, double aspect, double lensRadius,
                    const char* where) {
    if (!IsFinite(position) || !IsFinite(target) || !IsFinite(up))
        ThrowInput("{}: camera position, target and up must be finite", where);
    // Every camera (config, scene file, framing) passes here before Embree sees its rays.
    for (const Vec3& v : {position, target})
        if (!(std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}) <= kMaxSceneCoordinate))
            ThrowInput("{}: camera position and target ({}, {}, {}) must be within +-{:g} scene units", where, v.x, v.y,
                       v.z, kMaxSceneCoordinate);
    if (!(fovYDegrees > 0.0 && fovYDegrees < 180.0))
        ThrowInput("{}: vertical field of view {} degrees is not between 0 and 180", where, fovYDegrees);
    Vec3 view = target - position;
    if (Length(view) <= 1e-12 * std::max(1.0, Length(position)))
        ThrowInput("{}: camera target equals its position", where);
    Camera camera;
    camera.position = position;
    camera.forward = Normalize(view);
    Vec3 right = Cross(camera.forward, up);
    if (Length(right) <= 1e-9 * Length(up))
        ThrowInput("{}: camera up ({}, {}, {}) is parallel to the view direction", where, up.x, up.y, up.z);
    camera.right = Normalize(right);
    camera.up = Cross(camera.right, camera.forward);
    camera.tanHalfFovY = std::tan(0.5 * fovYDegrees * kPi / 180.0);
    camera.aspect = aspect;
    camera.lensRadius = lensRadius;
    return camera;
}

double CircleOfConfusionRadius(const SlmSpec& slm) {
    double radius = 0.0;
    for (int c = 0; c < kChannels; ++c) radius = std::max(radius, slm.TanThetaMax(c));
    return radius;
}

}  // namespace holo
