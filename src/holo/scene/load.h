// Scene files through assimp: glTF 2.0 (.gltf, .glb), OBJ, PLY, COLLADA and whatever else
// the installed assimp reads. docs/scene.md lists what is taken from a file and which
// problems are errors and which are warnings.
#pragma once

#include <string>
#include <vector>

#include "holo/scene/scene.h"

namespace holo {

struct SceneOptions;

struct LoadOptions {
    bool printWarnings = true;  // print each warning once on stderr as "holo: warning: ..."
    // A file's own animation (glTF, COLLADA through assimp): node transforms sampled at
    // `animationTime` seconds of animation number `animation` (-1: the file's rest pose).
    // Translation and scale are interpolated linearly, rotation by slerp; before the first key
    // and after the last the end keys hold. Skinning and morph targets are not applied.
    int animation = -1;
    double animationTime = 0.0;
};

struct SceneAnimation {
    std::string name;
    double durationSeconds = 0.0;
};

// The animations of a scene file, in file order. Throws InputError naming the file when it
// cannot be read.
std::vector<SceneAnimation> ListAnimations(const std::string& path);

// Loads a scene file, flattened into world space. Throws InputError naming the file (and the
// mesh) when the file is missing or unreadable, has no triangles, or has a vertex that is
// NaN or infinite. A texture that is missing, unreadable or not a PNG is a warning
// (Scene::warnings): the material falls back to its base colour factor.
Scene LoadScene(const std::string& path, const LoadOptions& options = {});

// The built-in demo scene after the paper's Figure 6 (docs/scene.md "Demo scene"): a green
// bunny in front, a red bunny behind and to the right, a white wall behind both, one point
// light, and a camera. Reads assets/bunny.ply from DemoAssetsDirectory().
Scene DemoScene(const LoadOptions& options = {});
// $HOLO_ASSETS_DIR when set, else the source tree's assets/ folder.
std::string DemoAssetsDirectory();

// options.file, or the demo scene when it is empty.
Scene LoadSceneFor(const SceneOptions& options, const LoadOptions& loadOptions = {});

}  // namespace holo
