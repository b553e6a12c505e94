// Where the points are recorded before propagation (hologram.wrp, docs/propagation.md
// "Recording planes"). The paper records every point on one plane beyond the scene, so a disk
// grows with the point's whole depth d'; a plane inside the depth range records the points
// behind it as diverging waves and those in front of it as converging ones (psf.h PrepareDisk),
// and several planes, one per slab of depth, each propagated to the SLM and summed, shrink the
// disks further. The scene does not move: a point stays at z = z_w - d'.
//
// The layout is chosen from the cost of a frame: fragments (proportional to the squared
// distance of each point to its plane, per channel's tan(theta_max)^2) against transforms (one
// forward transform per plane and channel, one inverse per channel; none at all when K = 0 and
// the points are splatted straight onto the SLM plane). For a given K the depths that minimise
// the fragments are a weighted 1-D k-means of the depths, solved exactly by dynamic programming
// over a histogram.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"

namespace holo {

struct RecordingPlanes {
    // Plane k sits at z = z_w - depths[k] (the points' d' coordinate), increasing in k. On the
    // SLM (K = 0): one entry, z_w.
    std::vector<double> depths{0.0};
    bool onSlm = false;  // K = 0: splat straight onto the SLM plane, no propagation

    int Count() const { return onSlm ? 0 : int(depths.size()); }
    // The plane a point of depth d' is recorded on: the nearest one (ties to the nearer SLM).
    int PlaneOf(double depth) const;
    bool operator==(const RecordingPlanes&) const = default;
};

// The paper's single plane at z_w (d' = 0).
RecordingPlanes PaperPlanes();
// The recording planes a frame at these options uses, for the up-front memory estimate: K of
// hologram.wrp = K (K = 0's SLM-sized plane counts as one), 1 for "paper" and for "auto"
// (whose layout the first frame chooses; the frame renderer checks that layout's memory then).
int MostRecordingPlanes(const RunOptions& options);
// K = 0: the SLM plane itself.
RecordingPlanes SlmPlane(double wrpDistance);

// The machine's costs of one frame's parts (seconds), for the layout choice.
struct FrameCosts {
    double fragment = 0.0;  // one fragment (pixel update) of the splat, all cores
    double point = 0.0;     // preparing and binning one point
    double plane = 0.0;     // one plane of one channel: clearing it, its forward transform and
                            // the transfer-function product added into the sum
    double inverse = 0.0;   // one channel's inverse transform and its SLM window
    double slmPlane = 0.0;  // K = 0: clearing one SLM-sized plane
    // The most planes whose transfer functions (one per plane and channel) fit the propagator's
    // cache: beyond, every frame would rebuild them.
    int maxPlanes = kMaxRecordingPlanes;
};

// The unit costs the frame cost is built from: seconds per fragment, per point, per n log2 n of
// one complex FFT, per value passed (a clear, copy or product). The defaults were measured on
// the 2-core development machine (holo render --stats with hologram.wrp = 0..3 at 1e5 points;
// the FFT's figure is BuiltinUnitCosts', by planner).
struct UnitCosts {
    double fragment = 1.0 / 6e9;
    double point = 0.3e-6;
    double fft = 0.17e-9;
    double pass = 0.3e-9;
    bool measured = false;  // read from frame_costs.json (holo bench), not the built-in figures
};

// The machine's unit costs: `<cache>/frame_costs.json` beside the FFT wisdom when holo bench has
// measured them there (a file that does not parse is ignored), else the figures measured on the
// 2-core development machine (docs/propagation.md "Recording planes").
UnitCosts MachineUnitCosts(const RunOptions& options);
// The built-in figures, for estimated or measured FFT plans (propagate.fft_planner).
UnitCosts BuiltinUnitCosts(FftPlanner planner);
// Writes `<cache>/frame_costs.json` (atomically); false when there is no cache directory.
bool SaveUnitCosts(const RunOptions& options, const UnitCosts& costs);

// The frame's costs from the machine's unit costs, scaled to the run's grids (transforms as
// n log n, clears and products as n).
FrameCosts DefaultFrameCosts(const RunOptions& options);
FrameCosts FrameCostsFrom(const RunOptions& options, const UnitCosts& unit);

// The expected fragments of `points` (all channels) recorded on `planes`: pi (r |d' - depth|
// tan(theta_c) / p)^2 per point, at least one.
double ExpectedFragments(const RunOptions& options, const HologramPoints& points, const RecordingPlanes& planes);
// The modelled frame time (seconds) of the splat and propagation for that layout.
double ModelledSeconds(const RunOptions& options, const HologramPoints& points, const RecordingPlanes& planes,
                       const FrameCosts& costs);

// The layout hologram.wrp asks for, for these points: "paper", the K of hologram.wrp (at
// hologram.wrp_depths when given, else the fewest-fragment depths), or with "auto" the K in
// 0..kMaxRecordingPlanes whose modelled time is least.
// Whether ChooseRecordingPlanes reads the points for these options: hologram.wrp = K > 0
// without hologram.wrp_depths (the fewest-fragment depths), or "auto" where it models the CPU
// backend's frame under the energy rule; every other layout follows from the options alone
// (the frame renderer then need not bring a device's points to the host to choose it).
bool PlanesNeedPoints(const RunOptions& options);
RecordingPlanes ChooseRecordingPlanes(const RunOptions& options, const HologramPoints& points,
                                      const FrameCosts& costs);

// The fewest-fragment depths of K >= 1 planes for these points (exact over a 512-bin
// histogram of the depths, each plane at the weighted mean of its slab).
RecordingPlanes FewestFragmentPlanes(const RunOptions& options, const HologramPoints& points, int count);
// The same for every K in 1..maxCount at once (element K - 1), from one dynamic programme.
std::vector<RecordingPlanes> FewestFragmentLayouts(const RunOptions& options, const HologramPoints& points,
                                                   int maxCount);

// "paper (1 plane at d' = 0 mm)", "3 planes at d' = 1.3, 4.4, 7.0 mm", "0 planes: the SLM".
std::string DescribePlanes(const RecordingPlanes& planes);

// The options with the layout fixed (hologram.wrp = K, hologram.wrp_depths), so that holo.toml
// repeats the run's bytes.
RunOptions WithPlanes(RunOptions options, const RecordingPlanes& planes);

}  // namespace holo
