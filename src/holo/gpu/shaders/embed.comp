#version 450
// Linear padding (propagate.padding = "linear", propagate/asm.cpp EmbedWindow): three
// channel planes of width x height, from `source` at `sourceOffset`, placed at (inX, inY) in
// three zeroed gridWidth x gridHeight planes of `grid`.
layout(local_size_x = 256) in;
layout(std430, set = 0, binding = 0) readonly buffer Source { vec2 source[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Grid { vec2 grid[]; };
layout(push_constant) uniform Push {
    int width, height;          // the recording plane
    int gridWidth, gridHeight;  // the padded transform grid
    int inX, inY;
    uint sourceOffset;          // values before the first channel's plane in `source`
    uint count;                 // 3 gridWidth gridHeight
} pc;

void main() {
    const uint gridPixels = uint(pc.gridWidth * pc.gridHeight), planePixels = uint(pc.width * pc.height);
    const uint step = gl_NumWorkGroups.x * 256u;
    for (uint n = gl_GlobalInvocationID.x; n < pc.count; n += step) {
        const uint channel = n / gridPixels, rest = n % gridPixels;
        const int x = int(rest % uint(pc.gridWidth)) - pc.inX, y = int(rest / uint(pc.gridWidth)) - pc.inY;
        vec2 value = vec2(0.0);
        if (x >= 0 && x < pc.width && y >= 0 && y < pc.height)
            value = source[pc.sourceOffset + channel * planePixels + uint(y * pc.width + x)];
        grid[n] = value;
    }
}
