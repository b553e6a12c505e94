// One row of a transfer function, vectorised (Highway, dispatched at run time): the values of
// asm.h TransferValue times a normalisation, rounded to complex float. TransferValue stays the
// definition; this is its fast form, and AsmTransferFill.* compares the two.
#pragma once

#include "holo/util/aligned.h"

namespace holo {

struct Pupil;

// What stays fixed along a row: TransferValue's arguments but fx.
struct TransferRow {
    double wavelength = 0.0;  // metres
    double z = 0.0;           // metres
    double pitch = 0.0;       // metres
    double uLimit = 0.0, vLimit = 0.0;  // band limit (infinite: none)
    const Pupil* pupil = nullptr;
    double fy = 0.0;    // the row's frequency (cycles per metre)
    double norm = 1.0;  // every value is multiplied by it
};

// row[k] = norm * TransferValue(fx[k], fy, ...) for k < count. The phase z w is reduced to a fraction of a cycle in double and its
// sine and cosine taken in double (Highway's, 3 ulp), so the values agree with TransferValue's
// to the float rounding.
void FillTransferRow(const TransferRow& spec, const double* fx, int count, Complex* row);

// The SIMD target FillTransferRow runs on here (Highway's name), for the disk cache's key.
const char* TransferFillTarget();

}  // namespace holo
