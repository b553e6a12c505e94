// A triangle scene flattened into world space (DESIGN.md pipeline: "scene (meshes, materials,
// lights, camera, SLM)"). Node transforms and instances are applied when loading, so every
// triangle is stored once per instance in world coordinates and one Embree geometry holds
// the whole scene. Scene units are metres (paper 3.3: one unit is one metre).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "holo/scene/camera.h"
#include "holo/scene/vec3.h"

namespace holo {

struct SceneOptions;

using Rgb = std::array<float, 3>;

// An 8-bit sRGB image (rows top to bottom), sampled bilinearly with repeat wrapping and
// converted to linear RGB on lookup. Texture coordinates follow assimp's convention: (0, 0)
// is the bottom-left corner of the image.
struct Texture {
    std::string name;  // file path or "*N" for an embedded image, for messages
    int width = 0;
    int height = 0;
    std::vector<uint8_t> srgb;  // width * height * 3

    Rgb SampleLinear(float u, float v) const;
};

// The sRGB transfer function to linear, one entry per 8-bit code (what SampleLinear reads).
const std::array<float, 256>& SrgbToLinearTable();

// Diffuse material: albedo = baseColor x texture(uv) x vertex colour (each when present).
struct Material {
    std::string name;
    Rgb baseColor{0.8f, 0.8f, 0.8f};  // linear
    int texture = -1;                 // index into Scene::textures, -1 for none
};

struct Light {
    enum class Type { Point, Directional } type = Type::Point;
    Vec3 position;             // point lights
    Vec3 direction{0, 0, -1};  // directional: unit direction the light travels
    // Point: radiant intensity (irradiance at unit distance, normal incidence). Directional:
    // irradiance at normal incidence. Colour times intensity, linear RGB.
    Rgb intensity{1, 1, 1};
};

// A camera as a file describes it, before the SLM's aspect ratio is applied.
struct SceneCamera {
    Vec3 position, target, up{0, 1, 0};
    double fovYDegrees = 40.0;
};

struct Scene {
    std::string source;  // file path, or "demo"

    // Vertices, world space. `positions` holds 3 floats per vertex plus one padding float at
    // the end (Embree reads vertex buffers with 16-byte loads).
    std::vector<float> positions;
    std::vector<float> normals;     // 3 per vertex (smooth normals are generated when absent)
    std::vector<float> uvs;         // 2 per vertex, or empty when no mesh has texture coordinates
    std::vector<float> colors;      // 3 per vertex (linear), or empty when no mesh has vertex colours
    std::vector<uint32_t> indices;  // 3 per triangle
    std::vector<uint32_t> triangleMaterial;  // 1 per triangle

    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Light> lights;          // from the file (config lights replace them)
    std::optional<SceneCamera> camera;  // from the file
    std::vector<std::string> warnings;  // what loading let pass (also printed once on stderr)

    std::size_t VertexCount() const { return normals.size() / 3; }
    std::size_t TriangleCount() const { return indices.size() / 3; }
    Vec3 Vertex(uint32_t i) const { return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]}; }
    Bounds3 ComputeBounds() const;

    // Appends a mesh given in its own frame, transformed by the 4x4 row-major affine matrix
    // `toWorld` (normals by its inverse transpose). uvs and colors may be empty. Returns the
    // first vertex index. Used by the loader, the demo scene and the tests.
    uint32_t AddMesh(const std::vector<float>& meshPositions, const std::vector<uint32_t>& meshIndices,
                     uint32_t material, const std::array<double, 16>& toWorld = kIdentity,
                     const std::vector<float>& meshNormals = {}, const std::vector<float>& meshUvs = {},
                     const std::vector<float>& meshColors = {});
    uint32_t AddMaterial(Material material);

    // Checks what the ray tracer relies on: at least one triangle, finite vertices, indices in
    // range. Throws InputError naming `source`.
    void Validate() const;

    static constexpr std::array<double, 16> kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

// What the shading of a surface point needs, from a triangle and barycentrics (b1, b2) in
// Embree's convention: p = (1 - b1 - b2) v0 + b1 v1 + b2 v2.
struct SurfaceSample {
    Vec3 position;
    Vec3 shadingNormal;    // unit, interpolated vertex normal
    Vec3 geometricNormal;  // unit, (v1 - v0) x (v2 - v0)
    Rgb albedo;
};
SurfaceSample SurfaceAt(const Scene& scene, uint32_t triangle, float b1, float b2);
Rgb AlbedoAt(const Scene& scene, uint32_t triangle, float b1, float b2);

// The camera and lights a run uses (docs/scene.md "Camera and lights"):
//  camera: the [scene] camera keys when any is given; else the file's camera (unless
//  scene.camera_from_file = false); else one framing the scene's bounds from +z.
//  lights: [[scene.lights]] when given; else the file's; else one point light at the camera.
// The camera's aspect is the SLM's W / H and its lens radius r_c (CircleOfConfusionRadius).
Camera ResolveCamera(const Scene& scene, const SceneOptions& options, const SlmSpec& slm);
std::vector<Light> ResolveLights(const Scene& scene, const SceneOptions& options, const Camera& camera);

}  // namespace holo
