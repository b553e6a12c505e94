// The per-light term of the diffuse shading (shade.h) in the common subset of C++20 and GLSL
// 4.50, shared by the CPU's Shade and the GPU's shading shader (gpu/shaders/shade.rgen):
// whether a point faces the light, its shadow ray (biased origin, direction, extent) and the
// irradiance the light brings when the ray is free. fragment_math.h explains the macros.
#ifndef HOLO_SHADE_SHADE_MATH_H
#define HOLO_SHADE_SHADE_MATH_H

#ifdef __cplusplus
#include <cmath>
#include <limits>
#define HOLO_SHADE_FN inline
#define HOLO_SHADE_OUT(type) type&
#define HOLO_SHADE_INFINITY std::numeric_limits<float>::infinity()
#define HOLO_SHADE_SQRT(x) std::sqrt(x)
namespace holo {
#else
#define HOLO_SHADE_FN
#define HOLO_SHADE_OUT(type) out type
#define HOLO_SHADE_INFINITY uintBitsToFloat(0x7f800000u)
#define HOLO_SHADE_SQRT(x) sqrt(x)
#endif

#define HOLO_LIGHT_POINT 0
#define HOLO_LIGHT_DIRECTIONAL 1
// 1 / pi in float (Lambertian radiance = albedo x irradiance / pi).
#define HOLO_SHADE_INV_PI 0.318309886183790671538f

// For a point p with normal n and a light of `type` at (lx, ly, lz) (point light: its
// position; directional: the unit direction its light travels), false when the point does not
// face the light (it then gets nothing from it); else the shadow ray (origin o = p + bias n,
// direction d, t in [0, tFar]) and `e`, the irradiance per unit intensity when the ray is free:
// cos(theta) / r^2 for a point light, cos(theta) for a directional one.
HOLO_SHADE_FN bool ShadowRay(int type, float lx, float ly, float lz, float px, float py, float pz, float nx,
                             float ny, float nz, float bias, HOLO_SHADE_OUT(float) ox,
                             HOLO_SHADE_OUT(float) oy, HOLO_SHADE_OUT(float) oz, HOLO_SHADE_OUT(float) dx,
                             HOLO_SHADE_OUT(float) dy, HOLO_SHADE_OUT(float) dz, HOLO_SHADE_OUT(float) tFar,
                             HOLO_SHADE_OUT(float) e) {
    // The geometry term from the point itself; only the ray leaves from the biased origin
    // (against self-intersection).
    ox = px + bias * nx;
    oy = py + bias * ny;
    oz = pz + bias * nz;
    if (type == HOLO_LIGHT_POINT) {
        const float tx = lx - px, ty = ly - py, tz = lz - pz;
        const float distance2 = tx * tx + ty * ty + tz * tz;
        if (!(distance2 > 0.0f)) return false;
        const float cosTheta = (tx * nx + ty * ny + tz * nz) / HOLO_SHADE_SQRT(distance2);
        if (!(cosTheta > 0.0f)) return false;
        e = cosTheta * (1.0f / distance2);
        dx = lx - ox;
        dy = ly - oy;
        dz = lz - oz;
        tFar = 1.0f - 1e-4f;  // stop short of the light
        return true;
    }
    dx = -lx;
    dy = -ly;
    dz = -lz;
    const float cosTheta = dx * nx + dy * ny + dz * nz;
    if (!(cosTheta > 0.0f)) return false;
    e = cosTheta;
    tFar = HOLO_SHADE_INFINITY;
    return true;
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_SHADE_FN
#undef HOLO_SHADE_OUT
#undef HOLO_SHADE_SQRT

#endif  // HOLO_SHADE_SHADE_MATH_H
