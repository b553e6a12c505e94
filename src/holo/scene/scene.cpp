#include "holo/scene/scene.h"

#include <algorithm>
#include <cmath>

#include "holo/core/options.h"
#include "holo/core/slm.h"
#include "holo/scene/surface_math.h"
#include "holo/util/error.h"
#include "holo/util/limits.h"

namespace holo {
namespace {

Vec3 Transform(const std::array<double, 16>& m, Vec3 p) {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
}

// Normals transform by the inverse transpose of the upper 3x3, that is its cofactor matrix
// divided by the determinant; only the determinant's sign matters here (normals are
// normalised afterwards), and it keeps normals outward under a mirroring transform.
std::array<double, 9> NormalMatrix(const std::array<double, 16>& m) {
    double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9], i = m[10];
    std::array<double, 9> cof{e * i - f * h, f * g - d * i, d * h - e * g, c * h - b * i, a * i - c * g,
                              b * g - a * h, b * f - c * e, c * d - a * f, a * e - b * d};
    double det = a * cof[0] + b * cof[1] + c * cof[2];
    if (det < 0)
        for (double& x : cof) x = -x;
    return cof;
}

}  // namespace

// sRGB transfer function to linear, one entry per 8-bit code.
const std::array<float, 256>& SrgbToLinearTable() {
    static const std::array<float, 256> table = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) {
            double c = i / 255.0;
            t[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
        }
        return t;
    }();
    return table;
}

Rgb Texture::SampleLinear(float u, float v) const {
    Rgb out;
    float rgb[3];
    SampleTextureLinear(width, height, 0, u, v, rgb HOLO_TEXEL_ARG(srgb.data(), SrgbToLinearTable().data()));
    for (int c = 0; c < 3; ++c) out[c] = rgb[c];
    return out;
}

Bounds3 Scene::ComputeBounds() const {
    Bounds3 bounds;
    for (std::size_t i = 0; i < VertexCount(); ++i) bounds.Extend(Vertex(uint32_t(i)));
    return bounds;
}

uint32_t Scene::AddMaterial(Material material) {
    materials.push_back(std::move(material));
    return uint32_t(materials.size() - 1);
}

uint32_t Scene::AddMesh(const std::vector<float>& meshPositions, const std::vector<uint32_t>& meshIndices,
                        uint32_t material, const std::array<double, 16>& toWorld,
                        const std::vector<float>& meshNormals, const std::vector<float>& meshUvs,
                        const std::vector<float>& meshColors) {
    HOLO_CHECK(meshPositions.size() % 3 == 0 && meshIndices.size() % 3 == 0);
    std::size_t count = meshPositions.size() / 3;
    HOLO_CHECK(meshNormals.empty() || meshNormals.size() == 3 * count);
    HOLO_CHECK(meshUvs.empty() || meshUvs.size() == 2 * count);
    HOLO_CHECK(meshColors.empty() || meshColors.size() == 3 * count);
    uint32_t first = uint32_t(VertexCount());
    if (!positions.empty()) positions.pop_back();  // the padding float

    // Vertex attributes that some meshes lack are filled with neutral values (uv 0, white).
    const bool withUvs = !uvs.empty() || !meshUvs.empty(),
               withColors = !colors.empty() || !meshColors.empty();
    if (withUvs && uvs.empty()) uvs.assign(2 * std::size_t(first), 0.0f);
    if (withColors && colors.empty()) colors.assign(3 * std::size_t(first), 1.0f);

    std::array<double, 9> nm = NormalMatrix(toWorld);
    std::vector<float> generated;
    if (meshNormals.empty()) {
        // Area-weighted smooth normals in the mesh's frame.
        generated.assign(3 * count, 0.0f);
        for (std::size_t t = 0; t + 2 < meshIndices.size(); t += 3) {
            Vec3 v[3];
            for (int k = 0; k < 3; ++k) {
                uint32_t i = meshIndices[t + k];
                v[k] = i < count
                           ? Vec3(meshPositions[3 * i], meshPositions[3 * i + 1], meshPositions[3 * i + 2])
                           : Vec3();
            }
            Vec3 n = Cross(v[1] - v[0], v[2] - v[0]);
            for (int k = 0; k < 3; ++k) {
                uint32_t i = meshIndices[t + k];
                if (i >= count) continue;
                generated[3 * i] += float(n.x), generated[3 * i + 1] += float(n.y),
                    generated[3 * i + 2] += float(n.z);
            }
        }
    }
    const std::vector<float>& normalsIn = meshNormals.empty() ? generated : meshNormals;

    positions.reserve(positions.size() + 3 * count + 1);
    normals.reserve(normals.size() + 3 * count);
    for (std::size_t i = 0; i < count; ++i) {
        Vec3 p =
            Transform(toWorld, {meshPositions[3 * i], meshPositions[3 * i + 1], meshPositions[3 * i + 2]});
        positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
        Vec3 n{normalsIn[3 * i], normalsIn[3 * i + 1], normalsIn[3 * i + 2]};
        n = {nm[0] * n.x + nm[1] * n.y + nm[2] * n.z, nm[3] * n.x + nm[4] * n.y + nm[5] * n.z,
             nm[6] * n.x + nm[7] * n.y + nm[8] * n.z};
        double length = Length(n);
        n = length > 0 && std::isfinite(length) ? n / length : Vec3(0, 0, 0);
        normals.insert(normals.end(), {float(n.x), float(n.y), float(n.z)});
        if (withUvs) {
            if (meshUvs.empty())
                uvs.insert(uvs.end(), {0.0f, 0.0f});
            else
                uvs.insert(uvs.end(), {meshUvs[2 * i], meshUvs[2 * i + 1]});
        }
        if (withColors) {
            if (meshColors.empty())
                colors.insert(colors.end(), {1.0f, 1.0f, 1.0f});
            else
                colors.insert(colors.end(),
                              {meshColors[3 * i], meshColors[3 * i + 1], meshColors[3 * i + 2]});
        }
    }
    positions.push_back(0.0f);
    for (uint32_t i : meshIndices) indices.push_back(first + i);
    triangleMaterial.insert(triangleMaterial.end(), meshIndices.size() / 3, material);
    return first;
}

void Scene::Validate() const {
    if (TriangleCount() == 0) ThrowInput("{}: the scene has no triangles", source);
    std::size_t count = VertexCount();
    HOLO_CHECK(positions.size() == 3 * count + 1);
    for (std::size_t i = 0; i < 3 * count; ++i)
        if (!std::isfinite(positions[i]))
            ThrowInput("{}: vertex {} has a non-finite coordinate ({})", source, i / 3, positions[i]);
        else if (!(std::abs(positions[i]) <= kMaxSceneCoordinate))  // Embree asserts near float's range
            ThrowInput("{}: vertex {} has a coordinate {} beyond +-{:g} scene units", source, i / 3, positions[i],
                       kMaxSceneCoordinate);
    for (uint32_t i : indices)
        if (i >= count) ThrowInput("{}: triangle index {} is out of range ({} vertices)", source, i, count);
    for (uint32_t m : triangleMaterial) HOLO_CHECK(m < materials.size());
    double area = 0.0;
    for (std::size_t t = 0; t < TriangleCount() && area == 0.0; ++t)
        area += Length(Cross(Vertex(indices[3 * t + 1]) - Vertex(indices[3 * t]),
                             Vertex(indices[3 * t + 2]) - Vertex(indices[3 * t])));
    if (!(area > 0.0)) ThrowInput("{}: every triangle of the scene has zero area", source);
}

Rgb AlbedoAt(const Scene& scene, uint32_t triangle, float b1, float b2) {
    const Material& material = scene.materials[scene.triangleMaterial[triangle]];
    Rgb albedo = material.baseColor;
    const uint32_t* tri = &scene.indices[3 * std::size_t(triangle)];
    if (material.texture >= 0 && !scene.uvs.empty()) {
        const float* uv = scene.uvs.data();
        float u = InterpolateFloat(b1, b2, uv[2 * tri[0]], uv[2 * tri[1]], uv[2 * tri[2]]);
        float v = InterpolateFloat(b1, b2, uv[2 * tri[0] + 1], uv[2 * tri[1] + 1], uv[2 * tri[2] + 1]);
        Rgb texel = scene.textures[material.texture].SampleLinear(u, v);
        for (int c = 0; c < 3; ++c) albedo[c] *= texel[c];
    }
    if (!scene.colors.empty()) {
        const float* col = scene.colors.data();
        for (int c = 0; c < 3; ++c)
            albedo[c] *= InterpolateFloat(b1, b2, col[3 * tri[0] + c], col[3 * tri[1] + c], col[3 * tri[2] + c]);
    }
    return albedo;
}

SurfaceSample SurfaceAt(const Scene& scene, uint32_t triangle, float b1, float b2) {
    const uint32_t* tri = &scene.indices[3 * std::size_t(triangle)];
    float v[9], n[9];
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) {
            v[3 * j + k] = scene.positions[3 * std::size_t(tri[j]) + k];
            n[3 * j + k] = scene.normals[3 * std::size_t(tri[j]) + k];
        }
    double position[3], geometric[3], shading[3];
    SurfaceGeometry(v, n, b1, b2, position, geometric, shading);
    SurfaceSample s;
    s.position = {position[0], position[1], position[2]};
    s.geometricNormal = {geometric[0], geometric[1], geometric[2]};
    s.shadingNormal = {shading[0], shading[1], shading[2]};
    s.albedo = AlbedoAt(scene, triangle, b1, b2);
    return s;
}

Camera ResolveCamera(const Scene& scene, const SceneOptions& options, const SlmSpec& slm) {
    double aspect = double(slm.width) / double(slm.height);
    double lensRadius = CircleOfConfusionRadius(slm);
    if (options.hasCamera)
        return LookAtCamera(Vec3(options.cameraPosition), Vec3(options.cameraTarget), Vec3(options.cameraUp),
                            options.fovY, aspect, lensRadius, "[scene] camera");
    if (options.cameraFromFile && scene.camera) {
        const SceneCamera& c = *scene.camera;
        std::string where = scene.source + ": camera";
        return LookAtCamera(c.position, c.target, c.up, c.fovYDegrees, aspect, lensRadius, where.c_str());
    }
    // Frame the bounds: a sphere around them fits the vertical and horizontal field of view.
    Bounds3 bounds = scene.ComputeBounds();
    Vec3 centre = bounds.Centre();
    double radius = std::max(0.5 * bounds.Diagonal(), 1e-6);
    double tanHalf = std::tan(0.5 * options.fovY * kPi / 180.0);
    double sinHalf = std::sin(std::atan(std::min(tanHalf, tanHalf * aspect)));
    double distance = radius / sinHalf;
    return LookAtCamera(centre + Vec3(0, 0, distance), centre, {0, 1, 0}, options.fovY, aspect, lensRadius,
                        "camera framing the scene");
}

std::vector<Light> ResolveLights(const Scene& scene, const SceneOptions& options, const Camera& camera) {
    std::vector<Light> lights;
    if (!options.lights.empty()) {
        for (const LightOptions& o : options.lights) {
            Light light;
            Rgb intensity;
            for (int c = 0; c < 3; ++c) intensity[c] = float(o.color[c] * o.intensity);
            light.intensity = intensity;
            if (o.type == LightOptions::Type::Point) {
                light.type = Light::Type::Point;
                light.position = Vec3(o.position);
            } else {
                light.type = Light::Type::Directional;
                Vec3 d(o.direction);
                if (!(Length(d) > 0)) ThrowInput("[[scene.lights]]: a directional light's direction is zero");
                light.direction = Normalize(d);
            }
            lights.push_back(light);
        }
        return lights;
    }
    if (!scene.lights.empty()) {
        for (std::size_t i = 0; i < scene.lights.size(); ++i) {
            const Light& l = scene.lights[i];
            if (l.type == Light::Type::Point &&
                !(std::max({std::abs(l.position.x), std::abs(l.position.y), std::abs(l.position.z)}) <=
                  kMaxSceneCoordinate))
                ThrowInput("{}: light {} at ({}, {}, {}) is beyond +-{:g} scene units", scene.source, i, l.position.x,
                           l.position.y, l.position.z, kMaxSceneCoordinate);
            for (float c : l.intensity)
                if (!(c >= 0.0f && c <= kMaxLightIntensity))
                    ThrowInput("{}: light {} has intensity {}, expected 0 to {:g}", scene.source, i, c,
                               kMaxLightIntensity);
        }
        return scene.lights;
    }
    // Default: a point light at the camera, bright enough for irradiance 1 at the scene's
    // centre (at normal incidence).
    Light light;
    light.type = Light::Type::Point;
    light.position = camera.position;
    double distance = Length(scene.ComputeBounds().Centre() - camera.position);
    float intensity = float(std::max(distance * distance, 1e-6));
    light.intensity = {intensity, intensity, intensity};
    lights.push_back(light);
    return lights;
}

}  // namespace holo
