// The point field on a recording plane (paper Eq. 6, DESIGN.md "Units and coordinates" and
// "Propagation"): point i at lateral (x_i, y_i) and remapped depth d'_i >= 0 behind the paper's
// WRP, at signed distance s_i = d'_i - planeDepth from the recording plane, adds
//     a_i exp(j (k R + phi_i)) [/ R]        (s_i >= 0, diverging),
//     a_i exp(j (pi + phi_i - k R)) [/ R]   (s_i < 0, converging),   R = sqrt(rho^2 + s_i^2),
// to every plane pixel within rho <= rho_max = r |s_i| tan(theta_max) (Eq. 5) whose angular
// segment (paper 3.4) is visible (a converging disk's segments turned by pi).
//
// AddPointField is the fast path: points prepared (psf.h), binned into tiles in index order,
// tiles accumulated in parallel (oneTBB) by the runtime-dispatched SIMD kernel (tile.h), then
// added onto the plane. Results are identical bytes for any thread count.
// AddPointFieldReference is the double-precision scalar definition, for tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "holo/core/options.h"
#include "holo/core/slm.h"
#include "holo/core/points.h"
#include "holo/splat/tile.h"
#include "holo/util/aligned.h"

namespace holo {

struct PointFieldSettings {
    double wavelength = 0.0;   // metres; the channel's laser
    double pitch = 0.0;        // metres; equals the grid's pitch
    double radiusScale = 1.0;  // r of Eq. 5
    TrigMode trig = TrigMode::Accurate;
    // Multiply by 1/R (R in metres). R is clamped to R >= p/2 so that a point on the WRP
    // (d' ~ 0) stays finite: such a disk covers at most the pixel under it.
    bool inverseR = false;
    // DESIGN.md "Colour and amplitude". The kernel's default is the paper's constant amplitude
    // (a on every pixel of the disk); runs take hologram.amplitude (default "energy": the
    // disk's energy is a^2, a pixel-less disk gives it to the nearest pixel) via FieldSettings.
    AmplitudeRule amplitude = AmplitudeRule::Paper;
    // The recording plane, as a depth in the points' own coordinate (DESIGN.md "Propagation"):
    // the plane z = z_w - planeDepth. 0 is the paper's WRP at z_w. A point of depth d' meets the
    // plane at signed distance d' - planeDepth: diverging when >= 0, converging when < 0.
    double planeDepth = 0.0;
    // Performance knobs, not physics: tile size, and whether the phase series may replace
    // the exact sqrt/divide form where it is within kPhaseSeriesTolerance.
    TileShape tile{};
    bool allowSeries = true;
};

// Counters of one or more AddPointField calls (added to, never reset by the kernel).
struct KernelStats {
    uint64_t points = 0;     // points whose disk reaches the plane and has a visible segment
    uint64_t fragments = 0;  // pixel updates: rho <= rho_max and segment visible
    uint64_t diskTiles = 0;  // (disk, tile) pairs visited
    uint64_t tiles = 0;      // tiles with at least one disk
};

// Adds the field of the points of `channel` (all points when channel < 0) onto `plane`, whose
// geometry is `grid` (centred on the optical axis). segmentMasks: optional per-point masks
// (indexed like `points`) of visible angular segments, bit s = segment s covering the polar
// angle [s, s + 1) 2 pi / 16 counter-clockwise from +x in hologram space (y up); nullptr: all
// visible. Throws InputError for impossible settings (wavelength >= 2 pitch, ...) or a point
// with a negative or non-finite depth or position.
void AddPointField(const HologramPoints& points, int channel, const PointFieldSettings& settings,
                   const PlaneGeometry& grid, ComplexPlane& plane, const uint16_t* segmentMasks = nullptr,
                   KernelStats* stats = nullptr);

// All three channels in one pass over the points (paper 3.4's multi-view splatting): each
// point goes to planes[points.channel[i]], with that channel's settings; points are prepared
// and binned into tiles once, and each tile accumulates its channels in turn. The same bytes
// as three AddPointField calls, one per channel. The settings must share trig, inverseR and
// the tile shape.
void AddPointFields(const HologramPoints& points, const std::array<PointFieldSettings, kChannels>& settings,
                    const PlaneGeometry& grid, std::array<ComplexPlane*, kChannels> planes,
                    const uint16_t* segmentMasks = nullptr, KernelStats* stats = nullptr);

// Several recording planes (hologram.wrp, docs/propagation.md "Recording planes"): point i goes
// to planes[planeOf[i] * kChannels + channel[i]], at signed distance depth[i] -
// planeDepths[planeOf[i]] from its plane (the settings' planeDepth is not used). All planes
// share `grid`. The same bytes as one AddPointFields call per plane on that plane's points.
void AddPointFieldsOnPlanes(const HologramPoints& points, const std::array<PointFieldSettings, kChannels>& settings,
                            const PlaneGeometry& grid, std::span<const double> planeDepths, const uint8_t* planeOf,
                            std::span<ComplexPlane* const> planes, const uint16_t* segmentMasks = nullptr,
                            KernelStats* stats = nullptr);

// Double-precision scalar reference: per point, per pixel of its bounding box, the formula
// above evaluated directly (atan2 for the segment, std::sin/std::cos or the paper's parabolas
// in double), summed in double and added onto the plane at the end. Same arguments.
void AddPointFieldReference(const HologramPoints& points, int channel, const PointFieldSettings& settings,
                            const PlaneGeometry& grid, ComplexPlane& plane,
                            const uint16_t* segmentMasks = nullptr, KernelStats* stats = nullptr);

// The DiskOptics of the settings (validated: throws InputError like AddPointField).
DiskOptics MakeDiskOptics(const PointFieldSettings& settings);

// The checks every splat makes of its input, an InputError naming the point: a finite
// position, a depth zero or positive and finite, a finite amplitude and phase.
void CheckHologramPoint(const HologramPoints& points, std::size_t i);
// CheckHologramPoint of every point, and a channel of 0, 1 or 2; the message is the lowest
// failing point's.
void CheckHologramPoints(const HologramPoints& points);

}  // namespace holo
