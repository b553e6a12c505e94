// A scene file through holo's loader, in-process, as `holo render` runs it: for .ply the guard
// in front of assimp, then assimp, then the checks on every vertex and light. Built once per
// format, HOLO_FUZZ_SCENE_EXTENSION naming it (".ply", ".obj", ".gltf").
#include "fuzz/fuzz_input.h"
#include "holo/scene/load.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, HOLO_FUZZ_SCENE_EXTENSION, [](const std::string& path) {
        holo::LoadScene(path, holo::LoadOptions{.printWarnings = false});
    });
}
