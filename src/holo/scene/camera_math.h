// The lens maths of camera.h in the common subset of C++20 and GLSL 4.50, so that the CPU's
// raycast scatterer and the GPU's primary rays (gpu/shaders/primary.rgen) put a sample's lens
// point at the same place. Vectors stay with the callers: these give the coefficients along
// the camera's right and up.
#ifndef HOLO_SCENE_CAMERA_MATH_H
#define HOLO_SCENE_CAMERA_MATH_H

#ifdef __cplusplus
#include <bit>
#include <cmath>
#include <cstdint>
#define HOLO_CAMERA_FN inline
#define HOLO_CAMERA_OUT(type) type&
#define HOLO_CAMERA_SQRT(x) std::sqrt(x)
#define HOLO_CAMERA_COSF(x) std::cos(x)
#define HOLO_CAMERA_SINF(x) std::sin(x)
#define HOLO_CAMERA_F64_BITS(high, low) std::bit_cast<double>((uint64_t(high) << 32) | uint64_t(low))
namespace holo {
#else
#define HOLO_CAMERA_FN
#define HOLO_CAMERA_OUT(type) out type
#define HOLO_CAMERA_SQRT(x) sqrt(x)
#define HOLO_CAMERA_COSF(x) cos(x)
#define HOLO_CAMERA_SINF(x) sin(x)
#define HOLO_CAMERA_F64_BITS(high, low) packDouble2x32(uvec2(low, high))
#endif

// 2 pi in double, by its bits (GLSL reads a double literal only with an LF suffix).
#define HOLO_CAMERA_TWO_PI HOLO_CAMERA_F64_BITS(0x401921fbu, 0x54442d18u)

// The point on the circle of confusion of radius `lensRadius` for (u, v) in [0, 1)^2, uniform
// over the disk (camera.h LensOffset): radius lensRadius sqrt(u), polar angle 2 pi v from
// `right` towards `up`, as `alongRight` right + `alongUp` up. The angle's cosine and sine are
// taken in float (error ~1e-7 of the radius): half the cost on the CPU, and GLSL has no
// double-precision trigonometry.
HOLO_CAMERA_FN void LensOffsetAlong(double lensRadius, double u, double v, HOLO_CAMERA_OUT(double) alongRight,
                                    HOLO_CAMERA_OUT(double) alongUp) {
    const double radius = lensRadius * HOLO_CAMERA_SQRT(u);
    const float angle = float(HOLO_CAMERA_TWO_PI * v);
    alongRight = radius * double(HOLO_CAMERA_COSF(angle));
    alongUp = radius * double(HOLO_CAMERA_SINF(angle));
}

// Pinhole NDC along one image axis (camera.h Project): the offset from the projection centre
// along the camera's right (or up), over depth times tan of the half field of view.
HOLO_CAMERA_FN double NdcAlong(double along, double depth, double tanHalfFov) {
    return along / (depth * tanHalfFov);
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_CAMERA_FN
#undef HOLO_CAMERA_OUT

#endif  // HOLO_SCENE_CAMERA_MATH_H
