#version 460
// An occlusion ray that reaches its aperture location: the segment is visible.
#extension GL_EXT_ray_tracing : require

layout(location = 0) rayPayloadInEXT uint blocked;

void main() { blocked = 0u; }
