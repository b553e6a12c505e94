// transfer_fill.h, compiled once per SIMD target by Highway's foreach_target.h and dispatched
// at run time. Per vector of bins, in double (as TransferValue):
//   w2 = 1/lambda^2 - fx^2 - fy^2, cycles = z sqrt(w2), t = cycles - round(cycles),
//   (cos, sin)(2 pi t) times norm; zero where |fx| > u_lim, w2 <= 0 or outside the pupil.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "holo/propagate/transfer_fill.cpp"
#include "holo/propagate/transfer_fill.h"

#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <cmath>

#include "holo/core/slm.h"
#include "holo/propagate/asm.h"

HWY_BEFORE_NAMESPACE();
namespace holo {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void FillTransferRowImpl(const TransferRow& spec, const double* fx, int count, Complex* row) {
    if (std::abs(spec.fy) > spec.vLimit) {
        for (int k = 0; k < count; ++k) row[k] = Complex(0.0f);
        return;
    }
    const hn::ScalableTag<double> d;
    using V = hn::Vec<decltype(d)>;
    const int lanes = int(hn::Lanes(d));
    // The same expressions, in the same order, as TransferValue and PupilPasses.
    const V inverseWavelengthSquared = hn::Set(d, 1.0 / (spec.wavelength * spec.wavelength));
    const V fySquared = hn::Set(d, spec.fy * spec.fy);
    const V z = hn::Set(d, spec.z), uLimit = hn::Set(d, spec.uLimit), norm = hn::Set(d, spec.norm);
    const V twoPi = hn::Set(d, kTwoPi), zero = hn::Zero(d);
    const double fMax = 0.5 / spec.pitch;
    const V pupilFMax = hn::Set(d, fMax);
    const V pupilCx = hn::Set(d, spec.pupil ? spec.pupil->cx : 0.0);
    const double pupilV = spec.pupil ? spec.fy / fMax - spec.pupil->cy : 0.0;
    const V pupilVSquared = hn::Set(d, pupilV * pupilV);
    const V pupilRadiusSquared = hn::Set(d, spec.pupil ? spec.pupil->radius * spec.pupil->radius : 0.0);
    HWY_ALIGN double re[hn::MaxLanes(d)], im[hn::MaxLanes(d)];
    int k = 0;
    for (; k + lanes <= count; k += lanes) {
        const V f = hn::LoadU(d, fx + k);
        const V w2 = hn::Sub(hn::Sub(inverseWavelengthSquared, hn::Mul(f, f)), fySquared);
        auto pass = hn::And(hn::Le(hn::Abs(f), uLimit), hn::Gt(w2, zero));
        if (spec.pupil) {
            const V u = hn::Sub(hn::Div(f, pupilFMax), pupilCx);
            pass = hn::And(pass, hn::Le(hn::Add(hn::Mul(u, u), pupilVSquared), pupilRadiusSquared));
        }
        const V cycles = hn::Mul(z, hn::Sqrt(hn::Max(w2, zero)));
        const V phase = hn::Mul(twoPi, hn::Sub(cycles, hn::Round(cycles)));
        hn::Store(hn::IfThenElseZero(pass, hn::Mul(norm, hn::Cos(d, phase))), d, re);
        hn::Store(hn::IfThenElseZero(pass, hn::Mul(norm, hn::Sin(d, phase))), d, im);
        for (int m = 0; m < lanes; ++m) row[k + m] = Complex(float(re[m]), float(im[m]));
    }
    for (; k < count; ++k) {
        std::complex<double> h = spec.norm * TransferValue(fx[k], spec.fy, spec.wavelength, spec.z, spec.pitch,
                                                           spec.uLimit, spec.vLimit, spec.pupil);
        row[k] = Complex(float(h.real()), float(h.imag()));
    }
}

const char* TransferFillTargetImpl() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace holo
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace holo {

HWY_EXPORT(FillTransferRowImpl);
HWY_EXPORT(TransferFillTargetImpl);

const char* TransferFillTarget() { return HWY_DYNAMIC_DISPATCH(TransferFillTargetImpl)(); }

void FillTransferRow(const TransferRow& spec, const double* fx, int count, Complex* row) {
    HWY_DYNAMIC_DISPATCH(FillTransferRowImpl)(spec, fx, count, row);
}

}  // namespace holo
#endif  // HWY_ONCE
