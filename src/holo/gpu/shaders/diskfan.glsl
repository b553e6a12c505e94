// What the mesh path's two stages (diskfan.mesh, diskpixel.frag; render.splat = "mesh",
// docs/gpu.md) share: the disks, the draw list, the fragment counters and the push constants.
// One draw per recording-plane slot (3 k + c): its disks are drawList[first .. first + count).
#define HOLO_FAN_DISKS 5  // disks per mesh workgroup: 5 x 16 triangles x 3 vertices <= 256

layout(std430, set = 0, binding = 0) readonly buffer Disks { GpuDisk disks[]; };
layout(std430, set = 0, binding = 1) readonly buffer DrawList { uint drawList[]; };
// Per (slot, 16 x 16 tile): the fragments added there (splat.comp's counters, so that the host
// sums them the same way; here one atomic per fragment).
layout(std430, set = 0, binding = 2) buffer Fragments { uint fragments[]; };

layout(push_constant) uniform Push {
    int gridWidth, gridHeight;
    int tilesX, tileCount;
    uint first, count;  // this slot's disks in drawList
    uint slot;          // 3 k + c
    int fastTrig;
    // fragment_math.h kCotEighthPi, kCotQuarterPi, kCotThreeEighthsPi, from the host.
    double cot1, cot2, cot3;
} pc;
