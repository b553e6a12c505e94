// PLY point and mesh files through holo's reader (io/ply.h): the header, then the vertex
// element and, when there is one, the face element.
#include "fuzz/fuzz_input.h"
#include "holo/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    return holo::fuzz::RunOnFile(data, size, ".ply", [](const std::string& path) {
        holo::ReadPlyElement(path);
        for (const holo::PlyElement& element : holo::ReadPlyHeader(path).elements)
            if (element.name == "face") holo::ReadPlyElement(path, "face");
    });
}
