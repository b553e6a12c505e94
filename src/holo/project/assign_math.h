// The per-point maths of AssignAndProject (project.cpp) in the common subset of C++20 and
// GLSL 4.50 (with GL_EXT_shader_explicit_arithmetic_types_int64), so that the CPU and the
// GPU's projection (gpu/shaders/project.comp) choose the same channel from the same random
// stream and put the point at the same place: the colour channel and amplitude (paper 3.2,
// Eq. 2 and 3; DESIGN.md "Colour and amplitude"), the random phase, the depth remap (Eq. 4)
// and the disk radius (Eq. 5). The CPU computes in double where DESIGN.md asks for it; the
// shader runs the same double arithmetic (GLSL has double add, multiply, divide and sqrt).
//
// With radiance c = (c0, c1, c2), channel k is drawn with probability p_k = c_k / sum c
// (Eq. 2) by comparing xi with the running sum (Eq. 3). The amplitude is
// a = sqrt(w (c0 + c1 + c2)), w the sample's Monte Carlo weight (1 for uniform samples):
// the expected intensity of channel k, p_k a^2 = w c_k, is proportional to its radiance.
//
// GLSL reads an unsuffixed literal as float: every literal below is exact in float, and
// the thirds are divided in double (double(1) / double(3)), so both languages compute the same.
#ifndef HOLO_PROJECT_ASSIGN_MATH_H
#define HOLO_PROJECT_ASSIGN_MATH_H

#include "holo/scene/camera_math.h"
#include "holo/util/random_math.h"

#ifdef __cplusplus
#include <algorithm>
#include <cmath>
#include <cstdint>
#define HOLO_ASSIGN_FN inline
#define HOLO_ASSIGN_CHANNEL uint8_t
#define HOLO_ASSIGN_SQRT(x) std::sqrt(x)
#define HOLO_ASSIGN_MAX(a, b) std::max(a, b)
namespace holo {
#else
#define HOLO_ASSIGN_FN
#define HOLO_ASSIGN_CHANNEL uint
#define HOLO_ASSIGN_SQRT(x) sqrt(x)
#define HOLO_ASSIGN_MAX(a, b) max(a, b)
#endif

// Eq. 3. A point without radiance (sum 0) takes channel floor(3 xi); its amplitude is 0.
HOLO_ASSIGN_FN HOLO_ASSIGN_CHANNEL ChooseChannel(float c0, float c1, float c2, double xi) {
    const double sum = double(c0) + double(c1) + double(c2);
    if (!(sum > 0.0))
        return HOLO_ASSIGN_CHANNEL(xi < double(1) / double(3) ? 0 : (xi < double(2) / double(3) ? 1 : 2));
    const double p0 = double(c0) / sum, p1 = double(c1) / sum;  // Eq. 2
    if (xi < p0) return HOLO_ASSIGN_CHANNEL(0);
    if (xi < p0 + p1) return HOLO_ASSIGN_CHANNEL(1);
    return HOLO_ASSIGN_CHANNEL(2);
}

HOLO_ASSIGN_FN float PointAmplitude(float c0, float c1, float c2, float weight) {
    const double sum = double(c0) + double(c1) + double(c2);
    return sum > 0.0 ? float(HOLO_ASSIGN_SQRT(double(weight) * sum)) : 0.0f;
}

// The even split, the baseline of the paper's Figure 5: point i of frame f takes channel
// (i + f) mod 3 whatever its colour, so each channel gets a third of the points (and static
// points cycle through the channels over the frames). Its amplitude a = sqrt(3 w c_k) keeps
// the expected intensity of channel k at w c_k, as the importance-sampled choice does.
HOLO_ASSIGN_FN HOLO_ASSIGN_CHANNEL EvenChannel(uint64_t index, uint64_t frame) {
    return HOLO_ASSIGN_CHANNEL((index + frame) % uint64_t(3));
}

HOLO_ASSIGN_FN float EvenAmplitude(float radianceOfChannel, float weight) {
    return radianceOfChannel > 0.0f
               ? float(HOLO_ASSIGN_SQRT(3.0 * double(weight) * double(radianceOfChannel)))
               : 0.0f;
}

// render.channel_select: the even split, or Eq. 3 with xi_i from the Channel stream of the
// frame key (RandomFrameKey(seed, frame)).
HOLO_ASSIGN_FN HOLO_ASSIGN_CHANNEL AssignedChannel(bool evenSplit, float c0, float c1, float c2,
                                                   uint64_t index, uint64_t frame, uint64_t frameKey) {
    if (evenSplit) return EvenChannel(index, frame);
    return ChooseChannel(c0, c1, c2, UnitDoubleOf(RandomIndexBits(frameKey, index, HOLO_PURPOSE_CHANNEL)));
}

// The amplitude that goes with the channel: the even split's sqrt(3 w c_k) or sqrt(w sum c).
HOLO_ASSIGN_FN float AssignedAmplitude(bool evenSplit, HOLO_ASSIGN_CHANNEL channel, float c0, float c1,
                                       float c2, float weight) {
    if (!evenSplit) return PointAmplitude(c0, c1, c2, weight);
    return EvenAmplitude(
        channel == HOLO_ASSIGN_CHANNEL(0) ? c0 : (channel == HOLO_ASSIGN_CHANNEL(1) ? c1 : c2), weight);
}

// render.point_phase: phi_i = 2 pi u from the Phase stream (a diffuse point), or 0.
HOLO_ASSIGN_FN float AssignedPhase(bool randomPhase, uint64_t index, uint64_t frameKey) {
    if (!randomPhase) return 0.0f;
    return float(HOLO_CAMERA_TWO_PI * UnitDoubleOf(RandomIndexBits(frameKey, index, HOLO_PURPOSE_PHASE)));
}

// Eq. 4: t = clamp((d - d_near) / (d_far - d_near), 0, 1), d' = d_min + (d_max - d_min) S(t),
// S(t) = t^2 (3 - 2 t).
HOLO_ASSIGN_FN double RemapDepth(double depth, double dNear, double dFar, double dMin, double dMax) {
    double t = (depth - dNear) / (dFar - dNear);
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    const double s = t * t * (3.0 - 2.0 * t);
    return dMin * (1.0 - s) + dMax * s;  // = d_min + (d_max - d_min) S, exact at both ends
}

// DESIGN.md "Units and coordinates": a point with remapped depth d' sits at z = z_w - d' in
// hologram space (the z of `holo points` PLY files).
HOLO_ASSIGN_FN double HologramZ(double wrpDistance, double depth) { return wrpDistance - depth; }

// Eq. 5: disk radius on the WRP, rho_max = r * d' * tan(theta_max).
HOLO_ASSIGN_FN double DiskRadius(double radiusScale, double depth, double tanThetaMax) {
    return radiusScale * depth * tanThetaMax;
}

// pi in double: in GLSL by its bits (an unsuffixed literal would be a float).
#ifdef __cplusplus
inline constexpr double kAssignPi = 3.14159265358979323846;
#else
#define kAssignPi packDouble2x32(uvec2(0x54442d18u, 0x400921fbu))
#endif

// One point's share of the energy its channel's WRP receives (DESIGN.md "Colour and
// amplitude"; EstimateWrpEnergy on the host, the splat's preparation on the device sum it):
// a^2 under hologram.amplitude = "energy"; under "paper" a^2 times the disk's area in pixels,
// pi (rho_max / p)^2, and with hologram.inverse_r over max(d'^2, p^2 / 4). The visible
// segments' share (the occlusion mask) is the caller's. Products and one quotient only, so
// that no compiler fuses them into another rounding.
HOLO_ASSIGN_FN double PointWrpEnergy(float amplitude, double depth, bool paperRule, bool inverseR,
                                     double radiusScale, double tanThetaMax, double pitch) {
    double e = double(amplitude) * double(amplitude);
    if (paperRule) {
        const double rho = DiskRadius(radiusScale, depth, tanThetaMax) / pitch;
        e *= kAssignPi * rho * rho;
        if (inverseR) e /= HOLO_ASSIGN_MAX(depth * depth, 0.25 * pitch * pitch);
    }
    return e;
}

#ifdef __cplusplus
}  // namespace holo
#endif
#undef HOLO_ASSIGN_FN
#undef HOLO_ASSIGN_SQRT
#undef HOLO_ASSIGN_MAX
#undef HOLO_ASSIGN_CHANNEL

#endif  // HOLO_PROJECT_ASSIGN_MATH_H
