// holo's hologram-space point files (DESIGN.md "Command-line contract", `holo field`): one
// PLY vertex per point with x y z (metres, hologram space), amplitude, phase (radians) and
// channel (0, 1, 2 for r, g, b). HologramPoints stores the depth d' behind the WRP instead of
// z: a point at depth d' sits at z = z_w - d' (DESIGN.md "Units and coordinates"), so
// reading takes d' = z_w - z and writing z = z_w - d'.
#pragma once

#include <span>
#include <string>

#include "holo/core/points.h"
#include "holo/io/ply.h"

namespace holo {

// Reads every vertex; x, y and z may be float or double (double keeps k d' exact to well
// under a milliradian), the others any PLY scalar type. Throws InputError naming the file, and
// the property and vertex where one is at fault: a missing property, a non-finite value, a
// negative amplitude, a channel that is not 0, 1 or 2, or a point in front of the WRP
// (z > z_w; within float rounding of z_w it is taken as d' = 0).
HologramPoints ReadHologramPly(const std::string& path, double wrpDistance);

// The columns of a hologram-space point cloud (one value per point each, z in hologram space),
// checked as ReadHologramPly checks a file's: messages read "WHERE I property 'z' = V: reason",
// `where` naming the source and its items ("FILE: vertex", "point_field: point").
struct HologramColumns {
    std::span<const double> x, y, z, amplitude, phase, channel;
};
HologramPoints HologramPointsFromColumns(const HologramColumns& columns, double wrpDistance, const std::string& where);

// Writes x y z as double, amplitude and phase as float, channel as uchar.
void WriteHologramPly(const std::string& path, const HologramPoints& points, double wrpDistance,
                      PlyFormat format = PlyFormat::BinaryLittleEndian);

}  // namespace holo
