// The camera of paper section 3.1 (DESIGN.md "Scattering"): a pinhole perspective camera
// whose projection centre is `position`, with an orthonormal frame (right, up, forward), the
// image plane at unit distance along `forward`, and a circle of confusion of radius
// `lensRadius` (r_c = tan(theta_max)) in the camera plane spanned by right and up.
//
// Image positions are NDC in [-1, 1]^2 (x to the right, y up). The image plane point of
// NDC (x, y) is position + forward + x tanHalfFovX right + y tanHalfFovY up, and the
// aspect ratio tanHalfFovX / tanHalfFovY equals the SLM's W / H.
#pragma once

#include "holo/core/slm.h"
#include "holo/scene/camera_math.h"
#include "holo/scene/vec3.h"

namespace holo {

struct Camera {
    Vec3 position{0, 0, 0};
    Vec3 right{1, 0, 0};
    Vec3 up{0, 1, 0};
    Vec3 forward{0, 0, -1};
    double tanHalfFovY = 0.36397;  // tan(20 deg)
    double aspect = 16.0 / 9.0;    // W / H
    double lensRadius = 0.0;       // r_c, scene units, the image plane being at unit distance

    double TanHalfFovX() const { return tanHalfFovY * aspect; }
};

// A camera looking from `position` at `target`; throws InputError (naming `where`) when the
// frame is degenerate (target at the position, up parallel to the view direction) or the
// values are not finite.
Camera LookAtCamera(Vec3 position, Vec3 target, Vec3 up, double fovYDegrees, double aspect, double lensRadius,
                    const char* where = "scene camera");

// r_c = tan(theta_max) of the widest channel (the longest wavelength): one circle of
// confusion whose rays cover every channel's viewing angle (paper Eq. 1 and section 3.1).
double CircleOfConfusionRadius(const SlmSpec& slm);

// Point on the circle of confusion for (u, v) in [0, 1)^2, uniform over the disk: radius
// r_c sqrt(u), polar angle 2 pi v measured from `right` towards `up`. A sector of the disk
// (angles [2 pi v0, 2 pi v1)) is v in [v0, v1) with u anywhere, which the occlusion stage
// uses to jitter one ray per disk segment (paper 3.4).
// camera_math.h LensOffsetAlong, which the GPU's primary rays run too.
inline Vec3 LensOffset(const Camera& camera, double u, double v) {
    double alongRight = 0.0, alongUp = 0.0;
    LensOffsetAlong(camera.lensRadius, u, v, alongRight, alongUp);
    return alongRight * camera.right + alongUp * camera.up;
}
inline Vec3 LensPoint(const Camera& camera, double u, double v) {
    return camera.position + LensOffset(camera, u, v);
}

// The lens point at polar coordinates (radius in scene units, angle from `right`).
inline Vec3 LensPointPolar(const Camera& camera, double radius, double angle) {
    return camera.position + radius * std::cos(angle) * camera.right + radius * std::sin(angle) * camera.up;
}

// The point of NDC (x, y) on the image plane (unit distance in front of the centre).
inline Vec3 ImagePlanePoint(const Camera& camera, double ndcX, double ndcY) {
    return camera.position + camera.forward + (ndcX * camera.TanHalfFovX()) * camera.right +
           (ndcY * camera.tanHalfFovY) * camera.up;
}

// Pinhole projection from the projection centre (paper 3.3): NDC and view-space depth
// d = (p - position) . forward, the depth Eq. 4 remaps. Undefined for depth <= 0.
struct ViewProjection {
    double ndcX, ndcY, depth;
};
inline ViewProjection Project(const Camera& camera, Vec3 p) {
    Vec3 q = p - camera.position;
    double depth = Dot(q, camera.forward);
    return {NdcAlong(Dot(q, camera.right), depth, camera.TanHalfFovX()),
            NdcAlong(Dot(q, camera.up), depth, camera.tanHalfFovY), depth};
}

}  // namespace holo
