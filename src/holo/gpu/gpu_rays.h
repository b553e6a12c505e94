// The layout of the buffers the GPU's rays read and write (shaders/occlusion.rgen,
// shaders/shade.rgen, shaders/intersect.rgen, shaders/primary.rgen, vulkan_rays.cpp) and the
// projection after the shading (shaders/project.comp), shared by C++ and GLSL like
// gpu_disk.h; std430.
#ifndef HOLO_GPU_GPU_RAYS_H
#define HOLO_GPU_GPU_RAYS_H

#ifdef __cplusplus
#include <cstdint>

#include "holo/scatter/image_sampling_math.h"
namespace holo {
#define HOLO_GPU_UINT uint32_t
#else
#define HOLO_GPU_UINT uint
#endif

// One frame's constants. Doubles first: std430 puts a double on 8 bytes.
struct GpuOcclusionFrame {
    double cameraPosition[3];
    double cameraRight[3];
    double cameraUp[3];
    double coneRadius[3];  // per channel, OcclusionCones
    uint64_t frameKey;     // RandomFrameKey(seed, frame)
    uint64_t purpose;      // RandomPurpose::Occlusion
    float bias;            // OcclusionSettings::bias
    HOLO_GPU_UINT count;   // points
    HOLO_GPU_UINT launchWidth;
    HOLO_GPU_UINT padding;
};

// The occlusion rays' culled segments are counted into this many words (point p's into word
// p mod HOLO_CULLED_WORDS, so that few invocations add to one word), which the host sums:
// OcclusionStats::segmentsCulled without the masks.
#define HOLO_CULLED_WORDS 1024
// The shading's shadow rays are counted the same way (shade.rgen).
#define HOLO_COUNT_WORDS HOLO_CULLED_WORDS

// One point: its position, the normal that culls its segments (OcclusionNormal) and its
// channel (the cone).
struct GpuOcclusionPoint {
    float position[3];
    float normal[3];
    HOLO_GPU_UINT channel;
    HOLO_GPU_UINT padding;
};

// The shading's constants: the ambient irradiance, the shadow bias, the counts.
struct GpuShadeFrame {
    float ambient[3];
    float bias;
    HOLO_GPU_UINT count;  // points
    HOLO_GPU_UINT lights;
    HOLO_GPU_UINT launchWidth;
    HOLO_GPU_UINT padding;
};

// One light (shade_math.h ShadowRay): type HOLO_LIGHT_POINT (`where` its position) or
// HOLO_LIGHT_DIRECTIONAL (`where` the unit direction its light travels), linear RGB intensity.
struct GpuLight {
    float where[3];
    float intensity[3];
    HOLO_GPU_UINT type;
    HOLO_GPU_UINT padding;
};

// One point to shade, and what the shader writes back: radiance and the shadow rays cast.
// The sample's Monte Carlo weight and its geometric normal (all zero where it has none) ride
// along for the projection (project.comp), which reads these buffers where the shading left
// them and writes the occlusion rays' points from them.
struct GpuShadePoint {
    float position[3];
    float normal[3];
    float albedo[3];
    float weight;
    float geometricNormal[3];
    HOLO_GPU_UINT padding;
};
struct GpuShadeResult {
    float radiance[3];
    HOLO_GPU_UINT rays;
};

// The projection's constants (project.comp, project.h ProjectConstants and the camera), in
// double as the CPU's; doubles first.
struct GpuProjectFrame {
    double cameraPosition[3];
    double cameraRight[3];
    double cameraUp[3];
    double cameraForward[3];
    double tanHalfFovX, tanHalfFovY;
    double halfWidth, halfHeight;  // metres: x = x_ndc W p / 2, y = y_ndc H p / 2
    double dNear, dFar, dMin, dMax;
    double radiusScale;
    double tanThetaMax[3];
    uint64_t frame, frameKey;
    HOLO_GPU_UINT count, launchWidth;
    HOLO_GPU_UINT randomPhase, evenSplit;  // render.point_phase = "random", render.channel_select = "even"
};
// viewports:K's draw on the device (viewdraw.comp): the frame key of its samples, the view
// pixels, the samples, the CDF's blocks (viewport_math.h); doubles first.
struct GpuViewDrawFrame {
    uint64_t frameKey;  // RandomFrameKey(seed, frame)
    HOLO_GPU_UINT pixels;
    HOLO_GPU_UINT samples;
    HOLO_GPU_UINT blocks;  // ceil(pixels / HOLO_VIEW_CDF_BLOCK)
    HOLO_GPU_UINT padding;
};

// project.comp's flags per workgroup: some point has light (amplitude > 0); some point fails
// the splat's checks (CheckHologramPoints: a non-finite value, a negative depth).
#define HOLO_PROJECT_LIT 1u
#define HOLO_PROJECT_INVALID 2u

// One projected point: the hologram point (x, y, d', amplitude, phase, channel) and its
// disk radius.
struct GpuProjectedPoint {
    double x, y, depth, diskRadius;
    float amplitude, phase;
    HOLO_GPU_UINT channel;
    HOLO_GPU_UINT padding;
};

// Closest hits of host rays (intersect.rgen): the counts, and one hit per ray.
struct GpuIntersectFrame {
    HOLO_GPU_UINT count;
    HOLO_GPU_UINT launchWidth;
};
struct GpuHit {
    float t, u, v;            // origin + t direction; barycentrics of vertices 1 and 2
    HOLO_GPU_UINT primitive;  // the triangle, 0xffffffff for a miss
};

// One primary ray's closest hit, image position, weight, lens point and direction.
struct GpuPrimarySample {
    GpuHit hit;
    float ndcX, ndcY, weight, lensX, lensY;
    float direction[3];
};

// The primary rays made on the device (primary.rgen, device_rays.h PrimaryRays): the camera,
// in double as the CPU's, and what the kind of rays needs. Where image_sampling_math.h is
// included (C++; primary.rgen includes it first, with its CDF table's buffer).
#ifdef HOLO_SCATTER_IMAGE_SAMPLING_MATH_H
struct GpuPrimaryFrame {
    double cameraPosition[3];
    double cameraRight[3];
    double cameraUp[3];
    double cameraForward[3];
    double tanHalfFovX, tanHalfFovY;
    double lensRadius;    // the circle of confusion's (samples)
    double lensX, lensY;  // the view's lens offset (pixel grid, one view)
    uint64_t frameKey;    // RandomFrameKey(seed, frame) (samples)
    ImageSampling sampling;
    HOLO_GPU_UINT count, launchWidth;
    HOLO_GPU_UINT pixelGrid;  // 1: a pixel grid of width x height, 0: samples
    int width, height;
    // Pixel grid: 0 for one view at (lensX, lensY); else the number of views, view v's lens
    // offset at table[2 v], table[2 v + 1] and its pixels at v width height + p.
    HOLO_GPU_UINT views;
};
#endif

// The primary hits made into surface points on the device (surface.comp): the camera (the
// view depth), the sRGB-to-linear table (scene.h SrgbToLinearTable), the samples, and where
// each attribute starts in the mesh's two buffers, in items: the vertex floats hold the
// positions (3 per vertex) from 0, then the normals (3), the texture coordinates (2) and the
// colours (3), the last two only where the scene has them (else HOLO_SURFACE_NONE); the
// triangle words hold the indices (3 per triangle) from 0, then each triangle's material.
#define HOLO_SURFACE_NONE 0xffffffffu
#define HOLO_SURFACE_GROUP 256
// With `pixels` (the gbuffer's view, a pixel grid), each of the `count` samples takes the
// primary sample of pixel UniformIndexOf(its GbufferPixel bits under frameKey, pixels), as the
// CPU's gbuffer draws them; with 0, sample i is primary sample i. `dense` (viewports:K's
// views): every sample is a point at its own slot, a miss a zero point (no scan).
struct GpuSurfaceFrame {
    double cameraPosition[3];
    double cameraForward[3];
    uint64_t frameKey;
    float toLinear[256];
    HOLO_GPU_UINT count;  // samples
    HOLO_GPU_UINT normalsAt, uvsAt, colorsAt;
    HOLO_GPU_UINT materialsAt;
    HOLO_GPU_UINT pixels;
    HOLO_GPU_UINT hostCopy;  // 1: also the host's copy (hostPoints, extras); 0: the device's only
    HOLO_GPU_UINT dense;
};
// One material (scene.h Material) with its texture's image where it has one and the scene
// texture coordinates: texture -1 for none, else the image's first byte in the texel buffer
// (8-bit sRGB, 3 bytes a texel, rows from the top) and its size.
struct GpuMaterial {
    float baseColor[3];
    int texture;
    HOLO_GPU_UINT first;
    int width, height;
    HOLO_GPU_UINT padding;
};
// What the host's ScenePoints keep of a surface point besides its GpuShadePoint.
struct GpuSurfaceExtra {
    float ndcX, ndcY, lensX, lensY, viewDepth;
};

#ifdef __cplusplus
static_assert(sizeof(ImageSampling) == 80, "ImageSampling must match its std430 layout");
static_assert(sizeof(GpuPrimaryFrame) == 248, "GpuPrimaryFrame must match the std430 layout of primary.rgen");
static_assert(sizeof(GpuPrimarySample) == 48,
              "GpuPrimarySample must match the std430 layout of primary.rgen");
static_assert(sizeof(GpuHit) == 16, "GpuHit must match the std430 layout of intersect.rgen");
static_assert(sizeof(GpuShadeFrame) == 32, "GpuShadeFrame must match the std430 layout of shade.rgen");
static_assert(sizeof(GpuLight) == 32, "GpuLight must match the std430 layout of shade.rgen");
static_assert(sizeof(GpuShadePoint) == 56, "GpuShadePoint must match the std430 layout of shade.rgen");
static_assert(sizeof(GpuShadeResult) == 16, "GpuShadeResult must match the std430 layout of shade.rgen");
static_assert(sizeof(GpuProjectFrame) == 224, "GpuProjectFrame must match the std430 layout of project.comp");
static_assert(sizeof(GpuProjectedPoint) == 48,
              "GpuProjectedPoint must match the std430 layout of project.comp");
static_assert(sizeof(GpuOcclusionFrame) == 128,
              "GpuOcclusionFrame must match the std430 layout of occlusion.rgen");
static_assert(sizeof(GpuViewDrawFrame) == 24, "GpuViewDrawFrame must match the std430 layout of viewdraw.comp");
static_assert(sizeof(GpuSurfaceFrame) == 1112, "GpuSurfaceFrame must match the std430 layout of surface.comp");
static_assert(sizeof(GpuMaterial) == 32, "GpuMaterial must match the std430 layout of surface.comp");
static_assert(sizeof(GpuSurfaceExtra) == 20, "GpuSurfaceExtra must match the std430 layout of surface.comp");
static_assert(sizeof(GpuOcclusionPoint) == 32,
              "GpuOcclusionPoint must match the std430 layout of occlusion.rgen");
}  // namespace holo
#endif
#undef HOLO_GPU_UINT

#endif  // HOLO_GPU_GPU_RAYS_H
