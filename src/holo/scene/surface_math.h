// What a surface point of the scene is, in the common subset of C++20 and GLSL 4.50 (with
// GL_EXT_shader_explicit_arithmetic_types_int64): the position, geometric and shading
// normals of a triangle at barycentrics (b1, b2), the bilinear sRGB texture lookup, the
// albedo (base colour x texture x vertex colour), and the turn of both normals to the side
// the eye sees. scene.cpp SurfaceAt, AlbedoAt and Texture::SampleLinear, scatter.cpp's
// StoreSurface and the GPU's surface pass (gpu/shaders/surface.comp) include this one file,
// so that a primary hit becomes the same point on either side.
//
// Vertex data comes in fetched (the caller reads its arrays); the texture's bytes and the
// sRGB-to-linear table are read through HOLO_TEXEL(byte) and HOLO_TO_LINEAR(code): C++ passes
// them as arguments (HOLO_TEXEL_PARAM, HOLO_TEXEL_ARG); a shader defines both macros as its
// buffers before including this file and passes nothing. The order of every operation is the
// CPU's (products of a double and a float in double, of two floats in float), so the CPU's
// bits are those it computed before this file existed.
#ifndef HOLO_SCENE_SURFACE_MATH_H
#define HOLO_SCENE_SURFACE_MATH_H

#ifdef __cplusplus
#include <cmath>
#include <cstdint>
// Forced inline: each is a few dozen operations on small arrays, which then stay in registers
// (out of line, StoreSurface's facing test went through memory: 2% of the CPU's raycast).
#if defined(__GNUC__)
#define HOLO_SURFACE_FN inline __attribute__((always_inline))
#else
#define HOLO_SURFACE_FN inline
#endif
#define HOLO_SURFACE_OUT(type, name, n) type (&name)[n]
#define HOLO_SURFACE_INOUT(type, name, n) type (&name)[n]
#define HOLO_SURFACE_IN(type, name, n) const type (&name)[n]
#define HOLO_SURFACE_UINT uint32_t
#define HOLO_SURFACE_SQRT(x) std::sqrt(x)
#define HOLO_SURFACE_FLOOR(x) std::floor(x)
#define HOLO_SURFACE_FINITE(x) std::isfinite(x)
#define HOLO_SURFACE_TINY 1e-12
#define HOLO_TEXEL_PARAM , const uint8_t* texels, const float* toLinear
#define HOLO_TEXEL_ARG(bytes, table) , bytes, table
#define HOLO_TEXEL(b) texels[b]
#define HOLO_TO_LINEAR(code) toLinear[code]
namespace holo {
#else
#define HOLO_SURFACE_FN
#define HOLO_SURFACE_OUT(type, name, n) out type name[n]
#define HOLO_SURFACE_INOUT(type, name, n) inout type name[n]
#define HOLO_SURFACE_IN(type, name, n) in type name[n]
#define HOLO_SURFACE_UINT uint
#define HOLO_SURFACE_SQRT(x) sqrt(x)
#define HOLO_SURFACE_FLOOR(x) floor(x)
#define HOLO_SURFACE_FINITE(x) (!isnan(x) && !isinf(x))
#define HOLO_SURFACE_TINY 1e-12lf
#define HOLO_TEXEL_PARAM
#define HOLO_TEXEL_ARG(bytes, table)
#endif

// Triangle (v0, v1, v2) at barycentrics (b1, b2) in Embree's convention, p = (1 - b1 - b2) v0 +
// b1 v1 + b2 v2: the position, the unit geometric normal (v1 - v0) x (v2 - v0) ((0, 0, 1) for
// a degenerate triangle) and the unit interpolated vertex normal (the geometric one where the
// normals cancel). v and n hold the three vertices' x, y, z in turn.
HOLO_SURFACE_FN void SurfaceGeometry(HOLO_SURFACE_IN(float, v, 9), HOLO_SURFACE_IN(float, n, 9), float b1, float b2,
                                     HOLO_SURFACE_OUT(double, position, 3),
                                     HOLO_SURFACE_OUT(double, geometric, 3),
                                     HOLO_SURFACE_OUT(double, shading, 3)) {
    const double b0 = 1.0 - double(b1) - double(b2);
    for (int k = 0; k < 3; ++k) position[k] = b0 * double(v[k]) + double(b1) * double(v[3 + k]) + double(b2) * double(v[6 + k]);
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
        e1[k] = double(v[3 + k]) - double(v[k]);
        e2[k] = double(v[6 + k]) - double(v[k]);
    }
    double g[3];
    g[0] = e1[1] * e2[2] - e1[2] * e2[1];
    g[1] = e1[2] * e2[0] - e1[0] * e2[2];
    g[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const double lengthG = HOLO_SURFACE_SQRT(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (lengthG > 0.0) {
        for (int k = 0; k < 3; ++k) geometric[k] = g[k] / lengthG;
    } else {
        geometric[0] = 0.0, geometric[1] = 0.0, geometric[2] = 1.0;
    }
    double s[3];
    // b1 n and b2 n are float products, as the CPU's `b1 * n[...]` has always been.
    for (int k = 0; k < 3; ++k) s[k] = b0 * double(n[k]) + double(b1 * n[3 + k]) + double(b2 * n[6 + k]);
    const double lengthS = HOLO_SURFACE_SQRT(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (lengthS > HOLO_SURFACE_TINY) {
        for (int k = 0; k < 3; ++k) shading[k] = s[k] / lengthS;
    } else {
        for (int k = 0; k < 3; ++k) shading[k] = geometric[k];
    }
}

// Both normals turned to the side seen along `view` (from the eye towards the point): the
// geometric one against the view, the shading one to the geometric one's side.
HOLO_SURFACE_FN void FacingNormals(HOLO_SURFACE_IN(double, view, 3), HOLO_SURFACE_INOUT(double, geometric, 3),
                                   HOLO_SURFACE_INOUT(double, shading, 3)) {
    if (geometric[0] * view[0] + geometric[1] * view[1] + geometric[2] * view[2] > 0.0)
        for (int k = 0; k < 3; ++k) geometric[k] = -geometric[k];
    if (shading[0] * geometric[0] + shading[1] * geometric[1] + shading[2] * geometric[2] < 0.0)
        for (int k = 0; k < 3; ++k) shading[k] = -shading[k];
}

// One texel coordinate wrapped into [0, n) (repeat): the lookups below reach -1 .. n.
HOLO_SURFACE_FN int WrapTexel(int i, int n) {
    const int wrapped = i < 0 ? i + n : (i >= n ? i - n : i);
    return wrapped >= 0 && wrapped < n ? wrapped : 0;  // a non-finite coordinate reads texel 0
}

// The linear RGB of an 8-bit sRGB image of width x height (rows from the top, 3 bytes a texel
// from byte `first`) at texture coordinates (u, v), (0, 0) the image's bottom-left corner:
// repeat wrapping, texel centres at (i + 0.5) / width, bilinear between the four nearest
// texels after their conversion to linear.
HOLO_SURFACE_FN void SampleTextureLinear(int width, int height, HOLO_SURFACE_UINT first, float u, float v,
                                         HOLO_SURFACE_OUT(float, rgb, 3) HOLO_TEXEL_PARAM) {
    float x = (u - HOLO_SURFACE_FLOOR(u)) * float(width) - 0.5f;
    float y = (1.0f - (v - HOLO_SURFACE_FLOOR(v))) * float(height) - 0.5f;
    if (!HOLO_SURFACE_FINITE(x)) x = 0.0f;
    if (!HOLO_SURFACE_FINITE(y)) y = 0.0f;
    const float floorX = HOLO_SURFACE_FLOOR(x), floorY = HOLO_SURFACE_FLOOR(y);
    const int x0 = int(floorX), y0 = int(floorY);
    const float fx = x - floorX, fy = y - floorY;
    int xs[2], ys[2];
    xs[0] = WrapTexel(x0, width), xs[1] = WrapTexel(x0 + 1, width);
    ys[0] = WrapTexel(y0, height), ys[1] = WrapTexel(y0 + 1, height);
    float weights[4];
    weights[0] = (1.0f - fx) * (1.0f - fy), weights[1] = fx * (1.0f - fy);
    weights[2] = (1.0f - fx) * fy, weights[3] = fx * fy;
    for (int c = 0; c < 3; ++c) rgb[c] = 0.0f;
    for (int k = 0; k < 4; ++k) {
        const HOLO_SURFACE_UINT texel =
            first + (HOLO_SURFACE_UINT(ys[k >> 1]) * HOLO_SURFACE_UINT(width) + HOLO_SURFACE_UINT(xs[k & 1])) * 3u;
        for (int c = 0; c < 3; ++c) rgb[c] += weights[k] * HOLO_TO_LINEAR(HOLO_TEXEL(texel + HOLO_SURFACE_UINT(c)));
    }
}

// A value interpolated in float at barycentrics (b1, b2) from its three vertices' (a0, a1, a2).
HOLO_SURFACE_FN float InterpolateFloat(float b1, float b2, float a0, float a1, float a2) {
    const float b0 = 1.0f - b1 - b2;
    return b0 * a0 + b1 * a1 + b2 * a2;
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_SURFACE_FN
#undef HOLO_SURFACE_OUT
#undef HOLO_SURFACE_INOUT
#undef HOLO_SURFACE_IN
#undef HOLO_SURFACE_UINT
#undef HOLO_SURFACE_SQRT
#undef HOLO_SURFACE_FLOOR
#undef HOLO_SURFACE_FINITE
#undef HOLO_SURFACE_TINY
#undef HOLO_TEXEL_PARAM
#undef HOLO_TEXEL
#undef HOLO_TO_LINEAR

#endif  // HOLO_SCENE_SURFACE_MATH_H
