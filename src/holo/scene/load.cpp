#include "holo/scene/load.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "holo/core/options.h"
#include "holo/io/ply.h"
#include "holo/scene/png_texture.h"
#include "holo/util/error.h"

#if HOLO_HAVE_ASSIMP
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/BaseImporter.h>
#include <assimp/Importer.hpp>
#endif

#include "holo/scene/import_guard.h"

namespace holo {
namespace {

namespace fs = std::filesystem;

void Warn(Scene& scene, const LoadOptions& options, std::string message) {
    for (const std::string& w : scene.warnings)
        if (w == message) return;
    if (options.printWarnings) fmt::print(stderr, "holo: warning: {}\n", message);
    scene.warnings.push_back(std::move(message));
}

void CheckReadable(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) ThrowInput("{}: no such scene file", path);
    if (fs::is_directory(path, ec)) ThrowInput("{}: is a directory, not a scene file", path);
    // A pipe or a device (/dev/zero) has no size to bound the importer's reads by.
    if (!fs::is_regular_file(path, ec)) ThrowInput("{}: not a regular file (a pipe or a device?)", path);
    std::ifstream in(path, std::ios::binary);
    if (!in) ThrowInput("{}: cannot open the scene file for reading", path);
    char magic[4] = {};
    in.read(magic, sizeof magic);
    if (in.gcount() == 0) ThrowInput("{}: the scene file is empty", path);
    // assimp picks its PLY reader by extension, or by the "ply" signature when the extension is
    // unknown to it; both get the guard (docs/robustness.md).
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".ply" || (in.gcount() >= 4 && std::string_view(magic, 3) == "ply" &&
                          (magic[3] == '\n' || magic[3] == '\r')))
        CheckPlyForImport(path);
}

#if HOLO_HAVE_ASSIMP

// assimp picks the reader for a file by its extension; when that reader refuses the file, it
// tries every one of its ~40 readers on the bytes, and some of those read past a short buffer
// (a 26-byte ".gltf" file starting "irrmes": a heap overflow found by fuzz/scene.cpp). So only
// the readers that claim the file's extension stay registered; for an extension none claims,
// the readers of the formats holo documents (docs/scene.md). The others are unregistered and,
// no longer owned by the importer, deleted here.
void KeepOnlyReadersFor(Assimp::Importer& importer, const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    if (!ext.empty()) ext.erase(0, 1);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    auto claims = [](Assimp::BaseImporter* reader, const std::string& extension) {
        std::set<std::string> extensions;
        reader->GetExtensionList(extensions);
        return extensions.count(extension) > 0;
    };
    bool claimed = false;
    for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) claimed |= claims(importer.GetImporter(i), ext);
    const std::vector<std::string> documented = {"gltf", "glb", "obj", "ply", "dae"};
    std::vector<Assimp::BaseImporter*> removed;
    for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) {
        Assimp::BaseImporter* reader = importer.GetImporter(i);
        const bool keep = claimed ? claims(reader, ext)
                                  : std::any_of(documented.begin(), documented.end(),
                                                [&](const std::string& e) { return claims(reader, e); });
        if (!keep) removed.push_back(reader);
    }
    for (Assimp::BaseImporter* reader : removed) {
        if (importer.UnregisterLoader(reader) == aiReturn_SUCCESS) delete reader;
    }
}

std::array<double, 16> ToArray(const aiMatrix4x4& m) {
    return {m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4};
}

// Node transforms that an animation replaces (LoadOptions::animation).
using NodePose = std::map<const aiNode*, aiMatrix4x4>;

const aiMatrix4x4& LocalTransform(const aiNode* node, const NodePose& pose) {
    auto found = pose.find(node);
    return found == pose.end() ? node->mTransformation : found->second;
}

aiMatrix4x4 GlobalTransform(const aiNode* node, const NodePose& pose) {
    aiMatrix4x4 m;
    for (; node; node = node->mParent) m = LocalTransform(node, pose) * m;
    return m;
}

std::string MeshName(const aiMesh* mesh, unsigned index) {
    return mesh->mName.length ? fmt::format("mesh '{}'", mesh->mName.C_Str()) : fmt::format("mesh {}", index);
}

std::string Extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

// Material textures: decoded once per path (or embedded index) and shared.
class TextureLoader {
  public:
    TextureLoader(const aiScene* ai, Scene& scene, const std::string& path, const LoadOptions& options)
        : ai_(ai), scene_(scene), directory_(fs::path(path).parent_path()), options_(options) {}

    // Index into scene.textures, or -1 after a warning.
    int Load(const std::string& reference, const std::string& materialName) {
        auto found = cache_.find(reference);
        if (found != cache_.end()) return found->second;
        int index = Decode(reference, materialName);
        cache_[reference] = index;
        return index;
    }

  private:
    int Decode(const std::string& reference, const std::string& materialName) {
        Texture texture;
        std::string error;
        std::string where =
            fmt::format("{}: material '{}': texture '{}'", scene_.source, materialName, reference);
        if (const aiTexture* embedded = ai_->GetEmbeddedTexture(reference.c_str())) {
            texture.name = reference;
            if (embedded->mHeight == 0) {  // compressed image bytes
                if (!DecodePngMemory(embedded->pcData, embedded->mWidth, texture, error)) {
                    Warn(scene_, options_,
                         fmt::format(
                             "{} (embedded, format '{}') cannot be decoded ({}); holo reads PNG textures "
                             "only: using the base colour factor",
                             where, embedded->achFormatHint, error));
                    return -1;
                }
            } else {  // raw BGRA texels
                texture.width = int(embedded->mWidth);
                texture.height = int(embedded->mHeight);
                texture.srgb.resize(std::size_t(texture.width) * texture.height * 3);
                for (std::size_t i = 0; i < std::size_t(texture.width) * texture.height; ++i) {
                    texture.srgb[3 * i] = embedded->pcData[i].r;
                    texture.srgb[3 * i + 1] = embedded->pcData[i].g;
                    texture.srgb[3 * i + 2] = embedded->pcData[i].b;
                }
            }
        } else {
            fs::path file = fs::path(reference);
            if (file.is_relative()) file = directory_ / file;
            texture.name = file.string();
            std::error_code ec;
            if (!fs::is_regular_file(file, ec)) {
                Warn(scene_, options_,
                     fmt::format("{} is missing ({}): using the base colour factor", where, file.string()));
                return -1;
            }
            if (Extension(file.string()) != ".png") {
                Warn(
                    scene_, options_,
                    fmt::format("{} is not a PNG; holo reads PNG textures only: using the base colour factor",
                                where));
                return -1;
            }
            if (!DecodePngFile(file.string(), texture, error)) {
                Warn(scene_, options_,
                     fmt::format("{} cannot be read ({}): using the base colour factor", where, error));
                return -1;
            }
        }
        scene_.textures.push_back(std::move(texture));
        return int(scene_.textures.size() - 1);
    }

    const aiScene* ai_;
    Scene& scene_;
    fs::path directory_;
    const LoadOptions& options_;
    std::map<std::string, int> cache_;
};

void LoadMaterials(const aiScene* ai, Scene& scene, const std::string& path, const LoadOptions& options) {
    TextureLoader textures(ai, scene, path, options);
    for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
        const aiMaterial* m = ai->mMaterials[i];
        Material material;
        aiString name;
        material.name = m->Get(AI_MATKEY_NAME, name) == AI_SUCCESS ? name.C_Str() : fmt::format("#{}", i);
        aiColor4D color;
        if (aiGetMaterialColor(m, AI_MATKEY_BASE_COLOR, &color) == AI_SUCCESS ||
            aiGetMaterialColor(m, AI_MATKEY_COLOR_DIFFUSE, &color) == AI_SUCCESS)
            material.baseColor = {color.r, color.g, color.b};
        for (float& c : material.baseColor)
            if (!std::isfinite(c) || c < 0) c = 0;
        aiString texturePath;
        if (m->GetTexture(aiTextureType_BASE_COLOR, 0, &texturePath) == AI_SUCCESS ||
            m->GetTexture(aiTextureType_DIFFUSE, 0, &texturePath) == AI_SUCCESS)
            if (texturePath.length) material.texture = textures.Load(texturePath.C_Str(), material.name);
        scene.AddMaterial(std::move(material));
    }
    if (scene.materials.empty()) scene.AddMaterial(Material{"default"});
}

void CheckFiniteVertices(const aiScene* ai, const std::string& path) {
    for (unsigned i = 0; i < ai->mNumMeshes; ++i) {
        const aiMesh* mesh = ai->mMeshes[i];
        for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
            const aiVector3D& p = mesh->mVertices[v];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                ThrowInput("{}: {}: vertex {} is not finite ({}, {}, {})", path, MeshName(mesh, i), v, p.x,
                           p.y, p.z);
        }
    }
}

void AddNode(const aiScene* ai, const aiNode* node, const aiMatrix4x4& parent, const NodePose& pose, Scene& scene) {
    aiMatrix4x4 transform = parent * LocalTransform(node, pose);
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
        const aiMesh* mesh = ai->mMeshes[node->mMeshes[k]];
        if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        std::vector<float> positions(3 * std::size_t(mesh->mNumVertices)), normals, uvs, colors;
        for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
            positions[3 * v] = mesh->mVertices[v].x;
            positions[3 * v + 1] = mesh->mVertices[v].y;
            positions[3 * v + 2] = mesh->mVertices[v].z;
        }
        if (mesh->HasNormals()) {
            normals.resize(3 * std::size_t(mesh->mNumVertices));
            for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
                const aiVector3D& n = mesh->mNormals[v];
                bool finite = std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z);
                normals[3 * v] = finite ? n.x : 0.0f;
                normals[3 * v + 1] = finite ? n.y : 0.0f;
                normals[3 * v + 2] = finite ? n.z : 0.0f;
            }
        }
        if (mesh->HasTextureCoords(0)) {
            uvs.resize(2 * std::size_t(mesh->mNumVertices));
            for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
                uvs[2 * v] = mesh->mTextureCoords[0][v].x;
                uvs[2 * v + 1] = mesh->mTextureCoords[0][v].y;
            }
        }
        if (mesh->HasVertexColors(0)) {
            colors.resize(3 * std::size_t(mesh->mNumVertices));
            for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
                colors[3 * v] = mesh->mColors[0][v].r;
                colors[3 * v + 1] = mesh->mColors[0][v].g;
                colors[3 * v + 2] = mesh->mColors[0][v].b;
            }
        }
        std::vector<uint32_t> indices;
        indices.reserve(3 * std::size_t(mesh->mNumFaces));
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace& face = mesh->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines are not surfaces
            indices.insert(indices.end(), {face.mIndices[0], face.mIndices[1], face.mIndices[2]});
        }
        uint32_t material = std::min<uint32_t>(mesh->mMaterialIndex, uint32_t(scene.materials.size() - 1));
        scene.AddMesh(positions, indices, material, ToArray(transform), normals, uvs, colors);
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) AddNode(ai, node->mChildren[c], transform, pose, scene);
}

// assimp 5.2 stores a glTF camera's yfov multiplied by its aspect ratio in mHorizontalFOV,
// and COLLADA's (and the other importers') full horizontal angle.
double VerticalFovDegrees(const aiCamera* camera, const std::string& path, double slmAspect) {
    std::string ext = Extension(path);
    double aspect = camera->mAspect > 0 ? camera->mAspect : slmAspect;
    double radians;
    if (ext == ".gltf" || ext == ".glb")
        radians = camera->mAspect > 0 ? camera->mHorizontalFOV / camera->mAspect : camera->mHorizontalFOV;
    else
        radians = 2.0 * std::atan(std::tan(0.5 * camera->mHorizontalFOV) / aspect);
    return radians * 180.0 / kPi;
}

void LoadCameraAndLights(const aiScene* ai, const NodePose& pose, Scene& scene, const std::string& path,
                         const LoadOptions& options) {
    if (ai->mNumCameras > 0) {
        const aiCamera* c = ai->mCameras[0];
        aiMatrix4x4 m = GlobalTransform(ai->mRootNode->FindNode(c->mName), pose);
        aiMatrix3x3 r(m);
        // A glTF camera sits at its node's origin; assimp 5.2's glTF importer also copies the
        // node's translation into mPosition, which would count it twice.
        std::string ext = Extension(path);
        aiVector3D local = (ext == ".gltf" || ext == ".glb") ? aiVector3D(0, 0, 0) : c->mPosition;
        aiVector3D position = m * local, look = r * c->mLookAt, up = r * c->mUp;
        SceneCamera camera;
        camera.position = {position.x, position.y, position.z};
        camera.target = camera.position + Vec3(look.x, look.y, look.z);
        camera.up = {up.x, up.y, up.z};
        camera.fovYDegrees = VerticalFovDegrees(c, path, 16.0 / 9.0);
        scene.camera = camera;
        if (ai->mNumCameras > 1)
            Warn(scene, options,
                 fmt::format("{}: {} cameras; using the first ('{}')", path, ai->mNumCameras,
                             c->mName.C_Str()));
    }
    for (unsigned i = 0; i < ai->mNumLights; ++i) {
        const aiLight* l = ai->mLights[i];
        aiMatrix4x4 m = GlobalTransform(ai->mRootNode->FindNode(l->mName), pose);
        aiMatrix3x3 r(m);
        Light light;
        light.intensity = {l->mColorDiffuse.r, l->mColorDiffuse.g, l->mColorDiffuse.b};
        if (l->mType == aiLightSource_DIRECTIONAL) {
            aiVector3D d = r * l->mDirection;
            light.type = Light::Type::Directional;
            light.direction = Vec3(d.x, d.y, d.z);
            if (!(Length(light.direction) > 0)) continue;
            light.direction = Normalize(light.direction);
        } else if (l->mType == aiLightSource_POINT || l->mType == aiLightSource_SPOT) {
            aiVector3D p = m * l->mPosition;
            light.type = Light::Type::Point;
            light.position = {p.x, p.y, p.z};
            if (l->mType == aiLightSource_SPOT)
                Warn(scene, options,
                     fmt::format("{}: spot light '{}' is used as a point light (no cone)", path,
                                 l->mName.C_Str()));
        } else {
            Warn(scene, options,
                 fmt::format("{}: light '{}' of assimp type {} is not a point or directional light; ignored",
                             path, l->mName.C_Str(), int(l->mType)));
            continue;
        }
        if (!IsFinite(light.position) || !IsFinite(light.direction)) {
            Warn(scene, options,
                 fmt::format("{}: light '{}' has a non-finite position or direction; ignored", path,
                             l->mName.C_Str()));
            continue;
        }
        scene.lights.push_back(light);
    }
}

// Key interpolation at `ticks`: the two keys around it, the end keys held outside them.
template <typename Key>
std::pair<const Key*, double> Bracket(const Key* keys, unsigned count, double ticks) {
    if (count == 1 || ticks <= keys[0].mTime) return {keys, 0.0};
    for (unsigned k = 0; k + 1 < count; ++k)
        if (ticks < keys[k + 1].mTime) {
            const double span = keys[k + 1].mTime - keys[k].mTime;
            return {keys + k, span > 0 ? (ticks - keys[k].mTime) / span : 0.0};
        }
    return {keys + count - 1, 0.0};
}

aiVector3D Lerp(const aiVectorKey* keys, unsigned count, double ticks, aiVector3D rest) {
    if (count == 0) return rest;
    auto [key, t] = Bracket(keys, count, ticks);
    if (t == 0.0) return key->mValue;
    return key->mValue + float(t) * (key[1].mValue - key->mValue);
}

aiQuaternion Slerp(const aiQuatKey* keys, unsigned count, double ticks, aiQuaternion rest) {
    if (count == 0) return rest;
    auto [key, t] = Bracket(keys, count, ticks);
    if (t == 0.0) return key->mValue;
    aiQuaternion out;
    aiQuaternion::Interpolate(out, key->mValue, key[1].mValue, float(t));
    return out.Normalize();
}

// The local transforms animation `index` gives its nodes at `seconds`.
NodePose SampleAnimation(const aiScene* ai, int index, double seconds, const std::string& path) {
    if (index < 0) return {};
    if (unsigned(index) >= ai->mNumAnimations)
        ThrowInput("{}: no animation {} (the file has {})", path, index, ai->mNumAnimations);
    const aiAnimation* animation = ai->mAnimations[index];
    const double ticksPerSecond = animation->mTicksPerSecond > 0 ? animation->mTicksPerSecond : 1.0;
    const double ticks = seconds * ticksPerSecond;
    NodePose pose;
    for (unsigned c = 0; c < animation->mNumChannels; ++c) {
        const aiNodeAnim* channel = animation->mChannels[c];
        const aiNode* node = ai->mRootNode ? ai->mRootNode->FindNode(channel->mNodeName) : nullptr;
        if (!node) continue;
        aiVector3D scaling, position;
        aiQuaternion rotation;
        node->mTransformation.Decompose(scaling, rotation, position);
        scaling = Lerp(channel->mScalingKeys, channel->mNumScalingKeys, ticks, scaling);
        rotation = Slerp(channel->mRotationKeys, channel->mNumRotationKeys, ticks, rotation);
        position = Lerp(channel->mPositionKeys, channel->mNumPositionKeys, ticks, position);
        pose[node] = aiMatrix4x4(scaling, rotation, position);
    }
    return pose;
}

#endif  // HOLO_HAVE_ASSIMP

}  // namespace

std::vector<SceneAnimation> ListAnimations(const std::string& path) {
    CheckReadable(path);
#if HOLO_HAVE_ASSIMP
    Assimp::Importer importer;
    KeepOnlyReadersFor(importer, path);
    GuardedImport guard(path);
    const aiScene* ai = importer.ReadFile(path, 0);
    if (!ai) ThrowInput("{}: cannot read the scene: {}", path, importer.GetErrorString());
    std::vector<SceneAnimation> animations;
    for (unsigned i = 0; i < ai->mNumAnimations; ++i) {
        const aiAnimation* a = ai->mAnimations[i];
        const double ticksPerSecond = a->mTicksPerSecond > 0 ? a->mTicksPerSecond : 1.0;
        animations.push_back({a->mName.C_Str(), a->mDuration / ticksPerSecond});
    }
    return animations;
#else
    ThrowInput("{}: holo was built without assimp and cannot read scene files", path);
#endif
}

Scene LoadScene(const std::string& path, const LoadOptions& options) {
    CheckReadable(path);
#if HOLO_HAVE_ASSIMP
    Assimp::Importer importer;
    KeepOnlyReadersFor(importer, path);
    // A crash or hang inside assimp ends the executable with a message naming the file.
    GuardedImport guard(path);
    // Read without post-processing first: joining identical vertices would hide a NaN
    // vertex, and removing lines and points would leave assimp's own error message.
    const aiScene* raw = importer.ReadFile(path, 0);
    if (!raw) ThrowInput("{}: cannot read the scene: {}", path, importer.GetErrorString());
    CheckFiniteVertices(raw, path);
    bool surfaces = false;
    for (unsigned i = 0; i < raw->mNumMeshes; ++i)
        surfaces |=
            (raw->mMeshes[i]->mPrimitiveTypes & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON)) != 0;
    if (!surfaces)
        ThrowInput("{}: the scene has no triangles ({} meshes of points or lines only)", path,
                   raw->mNumMeshes);
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const aiScene* ai = importer.ApplyPostProcessing(
        aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_JoinIdenticalVertices |
        aiProcess_GenSmoothNormals | aiProcess_ValidateDataStructure);
    if (!ai) ThrowInput("{}: cannot process the scene: {}", path, importer.GetErrorString());
    Scene scene;
    scene.source = path;
    LoadMaterials(ai, scene, path, options);
    const NodePose pose = SampleAnimation(ai, options.animation, options.animationTime, path);
    if (ai->mRootNode) AddNode(ai, ai->mRootNode, aiMatrix4x4(), pose, scene);
    LoadCameraAndLights(ai, pose, scene, path, options);
    scene.Validate();
    return scene;
#else
    ThrowInput("{}: holo was built without assimp and cannot read scene files", path);
#endif
}

std::string DemoAssetsDirectory() {
    if (const char* dir = std::getenv("HOLO_ASSETS_DIR"); dir && *dir) return dir;
    return std::string(HOLO_SOURCE_DIR) + "/assets";
}

Scene LoadSceneFor(const SceneOptions& options, const LoadOptions& loadOptions) {
    return options.file.empty() ? DemoScene(loadOptions) : LoadScene(options.file, loadOptions);
}

}  // namespace holo
