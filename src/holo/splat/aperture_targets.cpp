// The aperture locations of one point's 16 occlusion segments in SIMD lanes (occlusion.h
// SegmentApertureTargets): SegmentApertureLocation's expressions in double, one segment per
// lane, multiplications and additions as the scalar code orders them (no fused multiply-add),
// with Highway's cosine and sine (3 ulp of double) in place of the C library's. The locations
// are rounded to float, so one differs from the scalar one only where a change of 3 ulp of a
// double crosses a float rounding boundary (about once in 1e8 coordinates). The C library's
// double sine and cosine were a third of the cost of making the occlusion rays.
// Compiled per SIMD target by Highway and dispatched at run time, as tile.cpp.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "holo/splat/aperture_targets.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include "holo/splat/occlusion.h"

HWY_BEFORE_NAMESPACE();
namespace holo {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void SegmentApertureTargetsImpl(const double* camera, double coneRadius, const float* u, const float* v, float* tx,
                                float* ty, float* tz) {
    const hn::ScalableTag<double> d;
    const hn::Rebind<float, decltype(d)> f;
    const int lanes = int(hn::Lanes(d));
    const auto cone = hn::Set(d, coneRadius), step = hn::Set(d, HOLO_OCCLUSION_SEGMENT_ANGLE);
    float* out[3] = {tx, ty, tz};
    // Every target's lane count (1 to 8 doubles) divides the 16 segments.
    for (int s = 0; s < kDiskSegments; s += lanes) {
        const auto us = hn::PromoteTo(d, hn::LoadU(f, u + s));
        const auto vs = hn::PromoteTo(d, hn::LoadU(f, v + s));
        const auto radius = hn::Mul(cone, hn::Sqrt(us));                     // SegmentApertureRadius
        const auto angle = hn::Mul(hn::Add(hn::Iota(d, double(s)), vs), step);  // SegmentApertureAngle
        const auto alongRight = hn::Mul(radius, hn::Cos(d, angle));
        const auto alongUp = hn::Mul(radius, hn::Sin(d, angle));
        for (int k = 0; k < 3; ++k) {
            // LensPointPolar: (position + (r cos) right) + (r sin) up, per component.
            const auto t = hn::Add(hn::Add(hn::Set(d, camera[k]), hn::Mul(alongRight, hn::Set(d, camera[3 + k]))),
                                   hn::Mul(alongUp, hn::Set(d, camera[6 + k])));
            hn::StoreU(hn::DemoteTo(f, t), f, out[k] + s);
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace holo
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace holo {

HWY_EXPORT(SegmentApertureTargetsImpl);

void SegmentApertureTargets(const Camera& camera, double coneRadius, const float* u, const float* v, float* tx,
                            float* ty, float* tz) {
    const double frame[9] = {camera.position.x, camera.position.y, camera.position.z, camera.right.x, camera.right.y,
                             camera.right.z,    camera.up.x,       camera.up.y,       camera.up.z};
    HWY_DYNAMIC_DISPATCH(SegmentApertureTargetsImpl)(frame, coneRadius, u, v, tx, ty, tz);
}

}  // namespace holo
#endif  // HWY_ONCE
