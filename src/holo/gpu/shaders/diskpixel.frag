#version 450
// One fragment of a disk's segment triangle (diskfan.mesh; render.splat = "mesh"): the same
// row constants (in double, here once per fragment) and fragment value as splat.comp, by the
// same functions (splat_row.glsl, splat_fragment.glsl); pixels outside the disk or outside the
// triangle's own segment are discarded, so the fragments are exactly the compute path's. The
// blend adds the value into the slot's RG32F attachment.
#extension GL_EXT_mesh_shader : require
#extension GL_GOOGLE_include_directive : require

#include "holo/splat/fragment_math.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/shaders/diskfan.glsl"
#include "holo/gpu/shaders/splat_row.glsl"

layout(location = 0) perprimitiveEXT flat in uvec2 diskSegment;
layout(location = 0) out vec2 value;

RowData row;  // this fragment's row of its disk
#define HOLO_ROW(slot) row
#include "holo/gpu/shaders/splat_fragment.glsl"

void main() {
    const int i = int(gl_FragCoord.x), j = int(gl_FragCoord.y);  // the pixel centre at (i + 1/2, j + 1/2)
    row = PrepareRow(disks[diskSegment.x], j, pc.cot1, pc.cot2, pc.cot3, true);
    if (i < row.begin || i >= row.end || SegmentOf(0, i) != int(diskSegment.y)) discard;
    atomicAdd(fragments[pc.slot * uint(pc.tileCount) + uint((j / HOLO_SPLAT_TILE) * pc.tilesX + i / HOLO_SPLAT_TILE)], 1u);
    value = FragmentAt(0, i, pc.fastTrig != 0);
}
