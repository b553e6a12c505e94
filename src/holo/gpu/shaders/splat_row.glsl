// The per-row and per-fragment maths of splatting on Vulkan, included by both splat paths
// (render.splat, docs/gpu.md): splat.comp (one thread per pixel, the row constants in shared
// memory) and diskpixel.frag (one fragment per pixel of a disk's triangle), so that the two
// cannot drift apart. Needs fragment_math.h and gpu_disk.h included first; the per-fragment
// functions follow in splat_fragment.glsl, once the includer has said where its rows live.
//
// PrepareRow is psf.h RowConstantsAt, DiskRowAt and the segment boundaries of
// VisibleRunsMasked, in double.

// One disk's constants for one grid row (psf.h RowConstants, DiskRow and the segment
// columns of that row).
struct RowData {
    double column;        // the disk's centre column, for the exact column offset
    float phase[5];
    float amplitude[4];
    float dySquared, depthPixels, depthSquared, pitchTurns;
    int begin, end;       // columns inside the disk
    int boundary[7];      // segment boundary columns (see SegmentOf)
    uint kind;            // bits 0-15 mask; 16-17 segment test; 18 exact; 19 inverseR
};
const uint kAllVisible = 0u, kCentreRow = 1u, kUpperHalf = 2u, kLowerHalf = 3u;
const uint kRowExact = 1u << 18, kRowInverseR = 1u << 19;

// psf.h ReduceTurns: x - round(x) in [-1/2, 1/2], by truncation.
double ReduceTurns(double x) {
    double r = x - trunc(x);
    if (r > 0.5LF) r -= 1.0LF;
    if (r < -0.5LF) r += 1.0LF;
    return r;
}

// Row j of `disk`; cot1..cot3: fragment_math.h kCotEighthPi, kCotQuarterPi,
// kCotThreeEighthsPi. With `everySegment` the boundaries are found even where the mask makes
// every segment of the row visible, so that SegmentOf names each column's segment.
RowData PrepareRow(GpuDisk disk, int j, double cot1, double cot2, double cot3, bool everySegment) {
    RowData r;
    for (int m = 0; m < 5; ++m) r.phase[m] = 0.0;
    for (int m = 0; m < 4; ++m) r.amplitude[m] = 0.0;
    for (int k = 0; k < 7; ++k) r.boundary[k] = 0;
    const double column = disk.column;
    r.column = column;
    const uint flags = disk.flags;
    const uint mask = flags & 0xFFFFu;
    const int terms = disk.phaseTerms;
    const bool inverseR = (flags & HOLO_DISK_INVERSE_R) != 0u;

    // psf.h DiskRowAt.
    const double dyUp = disk.row - double(j);
    const double dy2 = dyUp * dyUp;
    const double rest = disk.radiusSquared - dy2;
    r.begin = 0;
    r.end = 0;
    if (rest >= 0.0LF) {
        const double halfWidth = sqrt(rest);
        r.begin = int(ceil(column - halfWidth));
        r.end = int(floor(column + halfWidth)) + 1;
    }

    // psf.h RowConstantsAt, in double, then rounded to float.
    r.dySquared = float(dy2);
    r.depthPixels = disk.depthPixels;
    r.depthSquared = disk.depthSquared;
    r.pitchTurns = disk.pitchTurns;
    if (terms < 0) {
        r.phase[0] = float(ReduceTurns(disk.baseTurns));
        r.amplitude[0] = float(disk.amplitude[0]);
    } else {
        double shifted[5];
        shifted[0] = disk.baseTurns;
        for (int n = 1; n <= 4; ++n) shifted[n] = n <= terms ? disk.phase[n - 1] : 0.0LF;
        for (int k = 0; k < terms; ++k)
            for (int n = terms - 1; n >= k; --n) shifted[n] += dy2 * shifted[n + 1];
        shifted[0] = ReduceTurns(shifted[0]);
        for (int m = 0; m <= terms; ++m) r.phase[m] = float(shifted[m]);
        if (inverseR) {
            double amplitude[4];
            for (int n = 0; n < 4; ++n) amplitude[n] = disk.amplitude[n];
            for (int k = 0; k < 3; ++k)
                for (int n = 2; n >= k; --n) amplitude[n] += dy2 * amplitude[n + 1];
            for (int m = 0; m < 4; ++m) r.amplitude[m] = float(amplitude[m]);
        } else {
            r.amplitude[0] = float(disk.amplitude[0]);
        }
    }

    // psf.h VisibleRuns: along a row the polar angle is monotonic, so each segment is one
    // interval of columns, bounded where the row meets the boundary lines dx = dyUp cot(s pi/8).
    const double cot[7] = double[7](cot1, cot2, cot3, 0.0LF, -cot3, -cot2, -cot1);
    uint test = kAllVisible;
    if (!everySegment && (mask == 0xFFFFu || (dyUp > 0.0LF && (mask & 0x00FFu) == 0x00FFu) ||
                          (dyUp < 0.0LF && (mask & 0xFF00u) == 0xFF00u))) {
        test = kAllVisible;
    } else if (dyUp == 0.0LF) {
        test = kCentreRow;  // dx < 0: segment 8; dx >= 0: segment 0
        r.boundary[0] = int(ceil(column));
    } else if (dyUp > 0.0LF) {
        test = kUpperHalf;  // segment = #{k : i < boundary[k - 1]}
        for (int k = 1; k < 8; ++k) r.boundary[k - 1] = int(floor(column + dyUp * cot[k - 1])) + 1;
    } else {
        test = kLowerHalf;  // segment = 8 + #{k : i >= boundary[k - 1]}
        for (int k = 1; k < 8; ++k) r.boundary[k - 1] = int(ceil(column + dyUp * cot[k - 1]));
    }
    r.kind = mask | (test << 16) | (terms < 0 ? kRowExact : 0u) | (inverseR ? kRowInverseR : 0u);
    return r;
}
