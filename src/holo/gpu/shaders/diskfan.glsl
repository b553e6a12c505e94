// What the mesh path's two stages (diskfan.mesh, diskpixel.frag; render.splat = "mesh",
// docs/gpu.md) share: the disks, the draw list, the fragment counters and the push constants.
// A draw takes disks of one recording-plane slot (3 k + c): drawList[first .. first + count)
// for (first, count) = drawRanges[pc.draw], at most HOLO_FAN_CHUNK of them (gpu_disk.h), in
// workgroups of HOLO_FAN_DISKS.

layout(std430, set = 0, binding = 0) readonly buffer Disks { GpuDisk disks[]; };
layout(std430, set = 0, binding = 1) readonly buffer DrawList { uint drawList[]; };
// Per (slot, 16 x 16 tile): the fragments added there (splat.comp's counters, so that the host
// sums them the same way; here one atomic per fragment).
layout(std430, set = 0, binding = 2) buffer Fragments { uint fragments[]; };
// Each draw's (first, count) in drawList: the host's, or those prepare.comp pass 3 wrote.
layout(std430, set = 0, binding = 3) readonly buffer DrawRanges { uvec2 drawRanges[]; };

layout(push_constant) uniform Push {
    int gridWidth, gridHeight;
    int tilesX, tileCount;
    uint draw;   // this draw's drawRanges entry
    uint spare;
    uint slot;   // 3 k + c
    int fastTrig;
    // fragment_math.h kCotEighthPi, kCotQuarterPi, kCotThreeEighthsPi, from the host.
    double cot1, cot2, cot3;
} pc;
