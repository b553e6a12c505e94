// The vectorised disk loop of tile.h, compiled once per SIMD target by Highway's
// foreach_target.h and dispatched at run time (HWY_DYNAMIC_DISPATCH): one binary for any
// x86-64, AVX-512 where the CPU has it.
//
// Per batch of up to 32 rows of a disk in a tile, one row per double lane (PrepareRows, the
// SIMD form of psf.h DiskRowAt and RowConstantsAt): the span of columns inside the disk,
// clipped to the tile, and the row constants (the per-point phase series re-expanded in
// q = dx^2), rounded to float. Per row, the span split into runs of visible segments
// (psf.h VisibleRuns). Per fragment, in float vectors:
//   q = dx^2, turns = series(q) (or the exact rho^2 / (lambda (R + d')) form),
//   t = turns - round(turns), (sin, cos)(2 pi t) by polynomial or parabola,
//   re += a cos, im += a sin           (planar tile rows; a folded into the coefficients)
// The last vector of a run keeps the old values in lanes past the run; rows are padded so that
// its loads and stores stay inside the tile.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "holo/splat/tile.cpp"
#include "holo/splat/tile.h"

#include <hwy/cache_control.h>
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

#include "holo/util/error.h"

HWY_BEFORE_NAMESPACE();
namespace holo {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Per-disk constants of the sine/cosine step. Without 1/R the amplitude is constant over
// the disk and is folded into the coefficients: then re += a cos is an add of the cosine
// polynomial, and im += a sin = im + t (a P(t^2)) is one FMA (the sine's multiply by t fused
// with the accumulation). With 1/R the coefficients are the plain ones.
template <bool kInverseR>
struct TrigVectors {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    V sine[5], cosine[6];
    V fourAmplitude;  // fast trig: the parabolas' factor 4, times a

    HWY_INLINE explicit TrigVectors(float amplitude) {
        const D d;
        const float scale = kInverseR ? 1.0f : amplitude;
        for (int n = 0; n < 5; ++n) sine[n] = hn::Set(d, scale * kSinTurnsPoly[n]);
        for (int n = 0; n < 6; ++n) cosine[n] = hn::Set(d, scale * kCosTurnsPoly[n]);
        fourAmplitude = hn::Set(d, 4.0f * scale);
    }
};

// Up to kRowBatch rows of one disk in one tile, prepared together: the row's columns inside
// the disk (clipped to the tile) and its phase constants (psf.h RowConstantsAt: the per-point
// series re-expanded in q = dx^2, a Taylor shift by dy^2), computed in double SIMD lanes, one
// row per lane, then rounded to float. Scalar per-row set-up cost about as much as the
// fragments themselves; see the commit log.
constexpr int kRowBatch = 32;

template <int kTerms, bool kInverseR>
struct RowBatch {
    int32_t begin[kRowBatch], end[kRowBatch];
    float dx0[kRowBatch];                // begin - column
    float dySquared[kRowBatch];          // exact form
    float phase[kTerms + 1][kRowBatch];  // series in q, phase[0] reduced to [-1/2, 1/2]
    float amplitude[kInverseR ? kAmplitudeTerms : 1][kRowBatch];  // 1/R series in q
};

template <int kTerms, bool kExact, bool kInverseR>
HWY_INLINE void PrepareRows(const PreparedDisk& disk, int j0, int rows, int column0, int column1,
                            RowBatch<kTerms, kInverseR>& batch) {
    const hn::ScalableTag<double> dd;
    const hn::Rebind<float, decltype(dd)> df;
    const hn::Rebind<int32_t, decltype(dd)> di;
    using VD = hn::Vec<decltype(dd)>;
    const int lanes = int(hn::Lanes(dd));
    const VD column = hn::Set(dd, disk.column);
    const VD first = hn::Set(dd, double(column0)), last = hn::Set(dd, double(column1));
    for (int k = 0; k < rows; k += lanes) {
        const VD j = hn::Iota(dd, double(j0 + k));
        const VD dy = hn::Sub(hn::Set(dd, disk.row), j);
        const VD dy2 = hn::Mul(dy, dy);
        // DiskRowAt: (i - column)^2 + dy^2 <= radius^2, clipped to the tile's columns.
        const VD rest = hn::Sub(hn::Set(dd, disk.radiusSquared), dy2);
        const VD halfWidth = hn::Sqrt(hn::Max(rest, hn::Zero(dd)));
        const VD begin = hn::Min(hn::Max(hn::Ceil(hn::Sub(column, halfWidth)), first), last);
        VD end =
            hn::Max(hn::Min(hn::Add(hn::Floor(hn::Add(column, halfWidth)), hn::Set(dd, 1.0)), last), first);
        end = hn::IfThenElse(hn::Lt(rest, hn::Zero(dd)), begin, end);
        hn::StoreU(hn::DemoteTo(di, begin), di, batch.begin + k);
        hn::StoreU(hn::DemoteTo(di, end), di, batch.end + k);
        hn::StoreU(hn::DemoteTo(df, hn::Sub(begin, column)), df, batch.dx0 + k);
        if constexpr (kExact) {
            hn::StoreU(hn::DemoteTo(df, dy2), df, batch.dySquared + k);
            hn::StoreU(hn::Set(df, float(ReduceTurns(disk.baseTurns))), df, batch.phase[0] + k);
        } else {
            // Taylor shift of base + sum_n phase[n-1] s^n by s = q + dy^2.
            VD shifted[kTerms + 1];
            shifted[0] = hn::Set(dd, disk.baseTurns);
            for (int n = 1; n <= kTerms; ++n) shifted[n] = hn::Set(dd, disk.phase[n - 1]);
            for (int a = 0; a < kTerms; ++a)
                for (int n = kTerms - 1; n >= a; --n)
                    shifted[n] = hn::MulAdd(dy2, shifted[n + 1], shifted[n]);
            shifted[0] = hn::Sub(shifted[0], hn::Round(shifted[0]));
            for (int m = 0; m <= kTerms; ++m)
                hn::StoreU(hn::DemoteTo(df, shifted[m]), df, batch.phase[m] + k);
            if constexpr (kInverseR) {
                VD amp[kAmplitudeTerms];
                for (int n = 0; n < kAmplitudeTerms; ++n) amp[n] = hn::Set(dd, disk.amplitude[n]);
                for (int a = 0; a < kAmplitudeTerms - 1; ++a)
                    for (int n = kAmplitudeTerms - 2; n >= a; --n)
                        amp[n] = hn::MulAdd(dy2, amp[n + 1], amp[n]);
                for (int m = 0; m < kAmplitudeTerms; ++m)
                    hn::StoreU(hn::DemoteTo(df, amp[m]), df, batch.amplitude[m] + k);
            }
        }
    }
}

// The constants of row r of `batch` in vectors, for the fragments of that row.
template <int kTerms, bool kExact, bool kInverseR>
struct RowVectors {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    V phase[kTerms + 1];
    V amplitude[kInverseR ? kAmplitudeTerms : 1];
    V dySquared;

    HWY_INLINE RowVectors(const RowBatch<kTerms, kInverseR>& batch, int r, const PreparedDisk& disk) {
        const D d;
        for (int m = 0; m <= kTerms; ++m) phase[m] = hn::Set(d, batch.phase[m][r]);
        if constexpr (kInverseR && !kExact)
            for (int m = 0; m < kAmplitudeTerms; ++m) amplitude[m] = hn::Set(d, batch.amplitude[m][r]);
        if constexpr (kExact) amplitude[0] = hn::Set(d, float(disk.amplitude[0]));
        dySquared = hn::Set(d, kExact ? batch.dySquared[r] : 0.0f);
    }
};

// The disk's constants of the exact form, in vectors.
struct DiskVectors {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    V depthPixels, depthSquared, pitchTurns;

    HWY_INLINE explicit DiskVectors(const PreparedDisk& disk)
        : depthPixels(hn::Set(D(), float(disk.depthPixels))),
          depthSquared(hn::Set(D(), float(disk.depthPixels * disk.depthPixels))),
          pitchTurns(hn::Set(D(), float(disk.pitchTurns))) {}
};

// Adds the fragments of one row at column offsets dx onto the tile values re, im.
template <int kTerms, bool kExact, bool kInverseR, bool kFast>
HWY_INLINE void AddFragments(hn::Vec<hn::ScalableTag<float>> dx, hn::Vec<hn::ScalableTag<float>>& reValue,
                             hn::Vec<hn::ScalableTag<float>>& imValue, const RowVectors<kTerms, kExact, kInverseR>& row,
                             const DiskVectors& disk, const TrigVectors<kInverseR>& trig) {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    const D d;
    const V q = hn::Mul(dx, dx);
    // Phase in turns and, with 1/R, the amplitude.
    V turns, a;
    if constexpr (kExact) {
        const V s = hn::Add(q, row.dySquared);
        const V radius = hn::Sqrt(hn::Add(s, disk.depthSquared));  // R / p
        turns = hn::MulAdd(hn::Div(s, hn::Add(radius, disk.depthPixels)), disk.pitchTurns, row.phase[0]);
        if constexpr (kInverseR) a = hn::Div(row.amplitude[0], hn::Max(radius, hn::Set(d, 0.5f)));
    } else {
        turns = row.phase[kTerms];
        for (int m = kTerms - 1; m >= 0; --m) turns = hn::MulAdd(turns, q, row.phase[m]);
        if constexpr (kInverseR) {
            a = row.amplitude[kAmplitudeTerms - 1];
            for (int m = kAmplitudeTerms - 2; m >= 0; --m) a = hn::MulAdd(a, q, row.amplitude[m]);
        }
    }
    const V t = hn::Sub(turns, hn::Round(turns));
    if constexpr (kFast) {
        // Paper 3.4 parabolas on v = 2t (psf.h SinCosTurnsFast), times a.
        const V v = hn::Add(t, t);
        const V absV = hn::Abs(v);
        const V one = hn::Set(d, 1.0f);
        const V h = hn::Sub(absV, hn::Set(d, 0.5f));
        V scale = trig.fourAmplitude;
        if constexpr (kInverseR) scale = hn::Mul(scale, a);
        imValue = hn::MulAdd(hn::Mul(v, scale), hn::Sub(one, absV), imValue);
        reValue = hn::NegMulAdd(hn::Mul(h, scale), hn::Sub(one, hn::Abs(h)), reValue);
    } else {
        // Minimax polynomials (psf.h SinCosTurnsAccurate).
        const V t2 = hn::Mul(t, t);
        V s = trig.sine[4];
        s = hn::MulAdd(s, t2, trig.sine[3]);
        s = hn::MulAdd(s, t2, trig.sine[2]);
        s = hn::MulAdd(s, t2, trig.sine[1]);
        s = hn::MulAdd(s, t2, trig.sine[0]);
        V c = trig.cosine[5];
        c = hn::MulAdd(c, t2, trig.cosine[4]);
        c = hn::MulAdd(c, t2, trig.cosine[3]);
        c = hn::MulAdd(c, t2, trig.cosine[2]);
        c = hn::MulAdd(c, t2, trig.cosine[1]);
        c = hn::MulAdd(c, t2, trig.cosine[0]);
        if constexpr (kInverseR) {
            imValue = hn::MulAdd(s, hn::Mul(t, a), imValue);
            reValue = hn::MulAdd(c, a, reValue);
        } else {
            imValue = hn::MulAdd(s, t, imValue);
            reValue = hn::Add(c, reValue);
        }
    }
}

// Adds fragments [i, count) of a run whose fragment n lies at re[n], im[n] and column offset
// dx0 + n (dx: the offsets of fragments i, i + 1, ...). The last vector keeps the old values in
// lanes past the run (row padding).
template <int kTerms, bool kExact, bool kInverseR, bool kFast>
HWY_INLINE void AddRunFrom(float* HWY_RESTRICT re, float* HWY_RESTRICT im, int i, int count,
                           hn::Vec<hn::ScalableTag<float>> dx, const RowVectors<kTerms, kExact, kInverseR>& row,
                           const DiskVectors& disk, const TrigVectors<kInverseR>& trig) {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    const D d;
    const int lanes = int(hn::Lanes(d));
    const V step = hn::Set(d, float(lanes));
    for (; i + lanes <= count; i += lanes) {
        V reValue = hn::LoadU(d, re + i), imValue = hn::LoadU(d, im + i);
        AddFragments<kTerms, kExact, kInverseR, kFast>(dx, reValue, imValue, row, disk, trig);
        hn::StoreU(reValue, d, re + i);
        hn::StoreU(imValue, d, im + i);
        dx = hn::Add(dx, step);
    }
    if (i < count) {
        const auto mask = hn::FirstN(d, size_t(count - i));
        const V re0 = hn::LoadU(d, re + i), im0 = hn::LoadU(d, im + i);
        V reValue = re0, imValue = im0;
        AddFragments<kTerms, kExact, kInverseR, kFast>(dx, reValue, imValue, row, disk, trig);
        hn::StoreU(hn::IfThenElse(mask, reValue, re0), d, re + i);
        hn::StoreU(hn::IfThenElse(mask, imValue, im0), d, im + i);
    }
}

// One run of `count` fragments of row r of `batch`, starting at column offset dx0, onto the
// tile row re/im.
template <int kTerms, bool kExact, bool kInverseR, bool kFast>
HWY_INLINE void AddRun(float* HWY_RESTRICT re, float* HWY_RESTRICT im, int count, float dx0,
                       const RowBatch<kTerms, kInverseR>& batch, int r, const PreparedDisk& disk,
                       const DiskVectors& diskVectors, const TrigVectors<kInverseR>& trig) {
    const hn::ScalableTag<float> d;
    const RowVectors<kTerms, kExact, kInverseR> row(batch, r, disk);
    AddRunFrom<kTerms, kExact, kInverseR, kFast>(re, im, 0, count, hn::Add(hn::Set(d, dx0), hn::Iota(d, 0.0f)), row,
                                                 diskVectors, trig);
}

// Two whole rows r and r + 1 of `batch` (all segments visible) together: the vectors of both
// rows alternate in one loop while both have whole vectors left, then each row finishes on its
// own. A disk row of the SLM plane holds only a few vectors; one row at a time, each row's
// loop exit left little to overlap, two rows give the core two independent chains. Every
// fragment is computed and added as by AddRun, so the bytes are the same.
template <int kTerms, bool kExact, bool kInverseR, bool kFast>
HWY_INLINE void AddRowPair(TileAccumulator& tile, const RowBatch<kTerms, kInverseR>& batch, int j0, int r,
                           const PreparedDisk& disk, const DiskVectors& diskVectors,
                           const TrigVectors<kInverseR>& trig) {
    using D = hn::ScalableTag<float>;
    using V = hn::Vec<D>;
    const D d;
    const int lanes = int(hn::Lanes(d));
    const int column0 = tile.Column0(), row0 = tile.Row0();
    const int countA = std::max(0, batch.end[r] - batch.begin[r]);
    const int countB = std::max(0, batch.end[r + 1] - batch.begin[r + 1]);
    float* HWY_RESTRICT reA = tile.Re(j0 + r - row0) + (batch.begin[r] - column0);
    float* HWY_RESTRICT imA = tile.Im(j0 + r - row0) + (batch.begin[r] - column0);
    float* HWY_RESTRICT reB = tile.Re(j0 + r + 1 - row0) + (batch.begin[r + 1] - column0);
    float* HWY_RESTRICT imB = tile.Im(j0 + r + 1 - row0) + (batch.begin[r + 1] - column0);
    const RowVectors<kTerms, kExact, kInverseR> rowA(batch, r, disk), rowB(batch, r + 1, disk);
    V dxA = hn::Add(hn::Set(d, batch.dx0[r]), hn::Iota(d, 0.0f));
    V dxB = hn::Add(hn::Set(d, batch.dx0[r + 1]), hn::Iota(d, 0.0f));
    const V step = hn::Set(d, float(lanes));
    const int both = std::min(countA, countB);
    int i = 0;
    for (; i + lanes <= both; i += lanes) {
        V reValueA = hn::LoadU(d, reA + i), imValueA = hn::LoadU(d, imA + i);
        V reValueB = hn::LoadU(d, reB + i), imValueB = hn::LoadU(d, imB + i);
        AddFragments<kTerms, kExact, kInverseR, kFast>(dxA, reValueA, imValueA, rowA, diskVectors, trig);
        AddFragments<kTerms, kExact, kInverseR, kFast>(dxB, reValueB, imValueB, rowB, diskVectors, trig);
        hn::StoreU(reValueA, d, reA + i);
        hn::StoreU(imValueA, d, imA + i);
        hn::StoreU(reValueB, d, reB + i);
        hn::StoreU(imValueB, d, imB + i);
        dxA = hn::Add(dxA, step);
        dxB = hn::Add(dxB, step);
    }
    AddRunFrom<kTerms, kExact, kInverseR, kFast>(reA, imA, i, countA, dxA, rowA, diskVectors, trig);
    AddRunFrom<kTerms, kExact, kInverseR, kFast>(reB, imB, i, countB, dxB, rowB, diskVectors, trig);
}

// All rows of one disk inside the tile.
template <int kTerms, bool kExact, bool kInverseR, bool kFast>
HWY_NOINLINE uint64_t AddDisk(TileAccumulator& tile, const PreparedDisk& disk) {
    const int column0 = tile.Column0(), column1 = column0 + tile.Width();
    const int row0 = tile.Row0(), row1 = row0 + tile.Height();
    // Rows that can meet the tile's columns: |dy| <= sqrt(radius^2 - dxMin^2), dxMin the
    // distance from the centre to the nearest column of the tile.
    const double dxMin = disk.column - std::clamp(disk.column, double(column0), double(column1 - 1));
    const double rowReach2 = disk.radiusSquared - dxMin * dxMin;
    if (!(rowReach2 >= 0.0)) return 0;
    const double rowReach = std::sqrt(rowReach2);
    // Clamped in double before conversion: a disk far from the tile gives an empty range.
    const int jBegin = int(std::max(double(row0), std::ceil(disk.row - rowReach)));
    const int jEnd = int(std::min(double(row1), std::floor(disk.row + rowReach) + 1.0));
    // Whole double vectors of row constants must fit a batch.
    HOLO_CHECK(kRowBatch % int(hn::Lanes(hn::ScalableTag<double>())) == 0);
    uint64_t fragments = 0;
    const TrigVectors<kInverseR> trig(float(disk.amplitude[0]));
    const DiskVectors diskVectors(disk);
    RowBatch<kTerms, kInverseR> batch;
    for (int j0 = jBegin; j0 < jEnd; j0 += kRowBatch) {
        const int rows = std::min(kRowBatch, jEnd - j0);
        PrepareRows<kTerms, kExact, kInverseR>(disk, j0, rows, column0, column1, batch);
        if (disk.segmentMask == kAllSegments) {
            int r = 0;
            for (; r + 1 < rows; r += 2) {
                AddRowPair<kTerms, kExact, kInverseR, kFast>(tile, batch, j0, r, disk, diskVectors, trig);
                fragments += uint64_t(std::max(0, batch.end[r] - batch.begin[r]) +
                                      std::max(0, batch.end[r + 1] - batch.begin[r + 1]));
            }
            if (r < rows && batch.end[r] > batch.begin[r]) {
                const int begin = batch.begin[r], end = batch.end[r];
                AddRun<kTerms, kExact, kInverseR, kFast>(tile.Re(j0 + r - row0) + (begin - column0),
                                                         tile.Im(j0 + r - row0) + (begin - column0), end - begin,
                                                         batch.dx0[r], batch, r, disk, diskVectors, trig);
                fragments += uint64_t(end - begin);
            }
            continue;
        }
        for (int r = 0; r < rows; ++r) {
            const int begin = batch.begin[r], end = batch.end[r];
            if (begin >= end) continue;
            const int j = j0 + r;
            float* re = tile.Re(j - row0);
            float* im = tile.Im(j - row0);
            ColumnRun runs[8];
            const int runCount = VisibleRuns(disk, disk.row - j, begin, end, runs);
            for (int n = 0; n < runCount; ++n) {
                const ColumnRun run = runs[n];
                AddRun<kTerms, kExact, kInverseR, kFast>(
                    re + (run.begin - column0), im + (run.begin - column0), run.end - run.begin,
                    float(run.begin - disk.column), batch, r, disk, diskVectors, trig);
                fragments += uint64_t(run.end - run.begin);
            }
        }
    }
    return fragments;
}

using AddDiskFn = uint64_t (*)(TileAccumulator&, const PreparedDisk&);

template <bool kInverseR, bool kFast>
AddDiskFn SelectAddDisk(int phaseTerms) {
    switch (phaseTerms) {
        case 0:
        case 1:
            return &AddDisk<1, false, kInverseR, kFast>;
        case 2:
            return &AddDisk<2, false, kInverseR, kFast>;
        case 3:
            return &AddDisk<3, false, kInverseR, kFast>;
        case 4:
            return &AddDisk<4, false, kInverseR, kFast>;
        default:
            return &AddDisk<0, true, kInverseR, kFast>;
    }
}

uint64_t AccumulateDisksImpl(TileAccumulator& tile, const PreparedDisk* disks, const uint32_t* indices,
                             std::size_t count, TrigMode trig, bool inverseR) {
    const bool fast = trig == TrigMode::Fast;
    uint64_t fragments = 0;
    for (std::size_t n = 0; n < count; ++n) {
        const PreparedDisk& disk = disks[indices[n]];
        if (n + 1 < count) {  // the next disk is often far away in a large point set
            const char* next = reinterpret_cast<const char*>(disks + indices[n + 1]);
            for (std::size_t line = 0; line < sizeof(PreparedDisk); line += 64) hwy::Prefetch(next + line);
        }
        HOLO_CHECK(disk.inverseR == inverseR);
        const AddDiskFn add = inverseR ? (fast ? SelectAddDisk<true, true>(disk.phaseTerms)
                                               : SelectAddDisk<true, false>(disk.phaseTerms))
                                       : (fast ? SelectAddDisk<false, true>(disk.phaseTerms)
                                               : SelectAddDisk<false, false>(disk.phaseTerms));
        fragments += add(tile, disk);
    }
    return fragments;
}

// Adds the tile onto the interleaved complex plane: de-interleave, add, re-interleave.
void AddTileImpl(const TileAccumulator& tile, ComplexPlane& plane) {
    const hn::ScalableTag<float> d;
    const int lanes = int(hn::Lanes(d));
    const int column0 = tile.Column0(), row0 = tile.Row0();
    const int iBegin = std::max(0, column0), iEnd = std::min(plane.width, column0 + tile.Width());
    const int jBegin = std::max(0, row0), jEnd = std::min(plane.height, row0 + tile.Height());
    const int n = iEnd - iBegin;
    for (int j = jBegin; j < jEnd; ++j) {
        const float* HWY_RESTRICT re = tile.Re(j - row0) + (iBegin - column0);
        const float* HWY_RESTRICT im = tile.Im(j - row0) + (iBegin - column0);
        float* HWY_RESTRICT out =
            reinterpret_cast<float*>(plane.data.data() + std::size_t(j) * plane.width + iBegin);
        int i = 0;
        for (; i + lanes <= n; i += lanes) {
            hn::Vec<decltype(d)> outRe, outIm;
            hn::LoadInterleaved2(d, out + 2 * i, outRe, outIm);
            hn::StoreInterleaved2(hn::Add(outRe, hn::LoadU(d, re + i)), hn::Add(outIm, hn::LoadU(d, im + i)),
                                  d, out + 2 * i);
        }
        for (; i < n; ++i) {
            out[2 * i] += re[i];
            out[2 * i + 1] += im[i];
        }
    }
}

const char* TargetNameImpl() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace holo
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace holo {

HWY_EXPORT(AccumulateDisksImpl);
HWY_EXPORT(TargetNameImpl);
HWY_EXPORT(AddTileImpl);

uint64_t AccumulateDisks(TileAccumulator& tile, const PreparedDisk* disks, const uint32_t* indices,
                         std::size_t count, TrigMode trig, bool inverseR) {
    return HWY_DYNAMIC_DISPATCH(AccumulateDisksImpl)(tile, disks, indices, count, trig, inverseR);
}

const char* ActiveSimdTarget() { return HWY_DYNAMIC_DISPATCH(TargetNameImpl)(); }

void TileAccumulator::Reset(int column0, int row0, int width, int height) {
    HOLO_CHECK(width > 0 && height > 0);
    column0_ = column0;
    row0_ = row0;
    width_ = width;
    height_ = height;
    stride_ = (width + kRowPadding + 15) / 16 * 16;  // whole cache lines per row
    const std::size_t size = std::size_t(stride_) * std::size_t(height);
    if (re_.size() < size) {
        re_.resize(size);
        im_.resize(size);
    }
    std::fill(re_.begin(), re_.begin() + size, 0.0f);
    std::fill(im_.begin(), im_.begin() + size, 0.0f);
}

void TileAccumulator::AddTo(ComplexPlane& plane) const { HWY_DYNAMIC_DISPATCH(AddTileImpl)(*this, plane); }

}  // namespace holo
#endif  // HWY_ONCE
