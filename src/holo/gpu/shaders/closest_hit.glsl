// The closest hit of one ray against `scene` (intersect.rchit, .rmiss): t, barycentrics and
// triangle, or triangle 0xffffffff for a miss. For the ray generation shaders of host-made
// rays (intersect.rgen) and of the scatterers' primary rays (primary.rgen); the includer
// declares `scene` first.
layout(location = 0) rayPayloadEXT GpuHit hit;

GpuHit ClosestHit(vec3 origin, float tNear, vec3 direction, float tFar) {
    hit.t = 0.0;
    hit.u = 0.0;
    hit.v = 0.0;
    hit.primitive = 0xffffffffu;
    traceRayEXT(scene, gl_RayFlagsOpaqueEXT, 0xff, 0, 0, 0, origin, tNear, direction, tFar, 0);
    return hit;
}
