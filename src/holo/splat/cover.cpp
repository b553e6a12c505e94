// The pixel count of psf.h CoverDisk in SIMD lanes, one disk row per double lane: the
// expressions of DiskRowOf (IEEE square root, floor and ceil, no fused multiply-add), so the
// count is the scalar one to the last pixel. Preparing a point costs about a square root per
// disk row; at 1e5 points on the SLM plane that was a sixth of the splat stage in scalar code.
// Compiled per SIMD target by Highway and dispatched at run time, as tile.cpp.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "holo/splat/cover.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "holo/splat/psf.h"

HWY_BEFORE_NAMESPACE();
namespace holo {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

double CountDiskPixelsImpl(double column, double row, double radiusSquared, int j0, int j1) {
    const hn::ScalableTag<double> d;
    using V = hn::Vec<decltype(d)>;
    const int lanes = int(hn::Lanes(d));
    const V centre = hn::Set(d, column), centreRow = hn::Set(d, row), r2 = hn::Set(d, radiusSquared);
    const V last = hn::Set(d, double(j1)), one = hn::Set(d, 1.0), zero = hn::Zero(d);
    V sum = zero;
    for (int j = j0; j <= j1; j += lanes) {
        const V rows = hn::Iota(d, double(j));
        const V dy = hn::Sub(centreRow, rows);
        const V rest = hn::Sub(r2, hn::Mul(dy, dy));
        const V halfWidth = hn::Sqrt(hn::Max(rest, zero));
        const V begin = hn::Ceil(hn::Sub(centre, halfWidth));
        const V end = hn::Add(hn::Floor(hn::Add(centre, halfWidth)), one);
        const auto inside = hn::And(hn::Ge(rest, zero), hn::Le(rows, last));
        sum = hn::Add(sum, hn::IfThenElseZero(inside, hn::Max(hn::Sub(end, begin), zero)));
    }
    return hn::GetLane(hn::SumOfLanes(d, sum));  // whole numbers far below 2^53: exact in any order
}

}  // namespace HWY_NAMESPACE
}  // namespace holo
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace holo {

HWY_EXPORT(CountDiskPixelsImpl);

double CountDiskPixels(double column, double row, double radiusSquared, int j0, int j1) {
    return HWY_DYNAMIC_DISPATCH(CountDiskPixelsImpl)(column, row, radiusSquared, j0, j1);
}

}  // namespace holo
#endif  // HWY_ONCE
