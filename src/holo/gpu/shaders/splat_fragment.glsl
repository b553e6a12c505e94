// The per-fragment maths of splatting on Vulkan, after splat_row.glsl: psf.h FragmentValue in
// float and the segment test, on the row HOLO_ROW(slot) (a RowData the includer defines: in
// shared memory for splat.comp, a private variable for diskpixel.frag). A macro, not a
// RowData argument, so that the compute splat reads its rows in place in shared memory.

// The segment (0..15, counter-clockwise from +x with rows growing downwards) of column i of
// the row; -1 where its test is kAllVisible (PrepareRow found no boundaries).
int SegmentOf(int slot, int i) {
    const uint test = (HOLO_ROW(slot).kind >> 16) & 3u;
    if (test == kAllVisible) return -1;
    int segment = 0;
    if (test == kCentreRow) {
        segment = i < HOLO_ROW(slot).boundary[0] ? 8 : 0;
    } else if (test == kUpperHalf) {
        for (int k = 0; k < 7; ++k) segment += i < HOLO_ROW(slot).boundary[k] ? 1 : 0;
    } else {
        segment = 8;
        for (int k = 0; k < 7; ++k) segment += i >= HOLO_ROW(slot).boundary[k] ? 1 : 0;
    }
    return segment;
}

// Whether column i of row HOLO_ROW(slot) lies in a visible segment.
bool SegmentVisible(int slot, int i) {
    const int segment = SegmentOf(slot, i);
    return segment < 0 || ((HOLO_ROW(slot).kind >> uint(segment)) & 1u) != 0u;
}

// psf.h FragmentValue (the vector kernel's operation order): the disk's value at column i of
// the row, as (re, im).
vec2 FragmentAt(int slot, int i, bool fastTrig) {
    const float dx = float(double(i) - HOLO_ROW(slot).column);
    const float q = dx * dx;
    float turns, amplitude;
    if ((HOLO_ROW(slot).kind & kRowExact) != 0u) {
        const float s = q + HOLO_ROW(slot).dySquared;
        const float radius = sqrt(s + HOLO_ROW(slot).depthSquared);
        turns = fma(s / (radius + HOLO_ROW(slot).depthPixels), HOLO_ROW(slot).pitchTurns, HOLO_ROW(slot).phase[0]);
        amplitude = HOLO_ROW(slot).amplitude[0];
        if ((HOLO_ROW(slot).kind & kRowInverseR) != 0u) amplitude /= max(radius, 0.5);
    } else {
        turns = HOLO_ROW(slot).phase[4];
        for (int m = 3; m >= 0; --m) turns = fma(turns, q, HOLO_ROW(slot).phase[m]);
        amplitude = HOLO_ROW(slot).amplitude[3];
        for (int m = 2; m >= 0; --m) amplitude = fma(amplitude, q, HOLO_ROW(slot).amplitude[m]);
    }
    const float t = turns - roundEven(turns);
    float sine, cosine;
    if (fastTrig)
        SinCosTurnsFast(t, sine, cosine);
    else
        SinCosTurnsAccurate(t, sine, cosine);
    return vec2(amplitude * cosine, amplitude * sine);
}
