#include "holo/io/hologram_ply.h"

#include <cmath>
#include <utility>

#include "holo/util/error.h"

namespace holo {

HologramPoints ReadHologramPly(const std::string& path, double wrpDistance) {
    const std::string names[] = {"x", "y", "z", "amplitude", "phase", "channel"};
    PlyColumns columns = ReadPlyElement(path, "vertex", names);
    return HologramPointsFromColumns({columns.Column("x"), columns.Column("y"), columns.Column("z"),
                                      columns.Column("amplitude"), columns.Column("phase"), columns.Column("channel")},
                                     wrpDistance, path + ": vertex");
}

HologramPoints HologramPointsFromColumns(const HologramColumns& columns, double wrpDistance, const std::string& where) {
    const auto& [x, y, z, amplitude, phase, channel] = columns;
    const std::size_t count = x.size();
    for (auto [name, column] : {std::pair{"y", y}, std::pair{"z", z}, std::pair{"amplitude", amplitude},
                                std::pair{"phase", phase}, std::pair{"channel", channel}})
        if (column.size() != count) ThrowInput("{}s: '{}' has {} values, 'x' has {}", where, name, column.size(), count);
    // z stored as float is within a float ulp of the intended value: allow that much in front
    // of the WRP and clamp it to the WRP itself.
    const double slack = 4.0 * std::ldexp(std::abs(wrpDistance), -24) + 1e-15;
    HologramPoints points;
    points.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        auto bad = [&](const char* property, double value, const char* reason) {
            ThrowInput("{} {} property '{}' = {}: {}", where, i, property, value, reason);
        };
        if (!std::isfinite(x[i])) bad("x", x[i], "not finite");
        if (!std::isfinite(y[i])) bad("y", y[i], "not finite");
        if (!std::isfinite(z[i])) bad("z", z[i], "not finite");
        if (!std::isfinite(amplitude[i]) || amplitude[i] < 0.0)
            bad("amplitude", amplitude[i], "must be finite and >= 0");
        if (!std::isfinite(phase[i])) bad("phase", phase[i], "not finite");
        if (!(channel[i] == 0.0 || channel[i] == 1.0 || channel[i] == 2.0))
            bad("channel", channel[i], "must be 0, 1 or 2");
        double depth = wrpDistance - z[i];  // the point sits at z = z_w - d'
        if (depth < 0.0) {
            if (depth < -slack)
                ThrowInput("{} {} property 'z' = {}: in front of the WRP at z_w = {} (depth d' = z_w - z < 0)", where, i,
                           z[i], wrpDistance);
            depth = 0.0;
        }
        points.x[i] = x[i];
        points.y[i] = y[i];
        points.depth[i] = depth;
        points.amplitude[i] = float(amplitude[i]);
        points.phase[i] = float(phase[i]);
        points.channel[i] = uint8_t(channel[i]);
    }
    return points;
}

void WriteHologramPly(const std::string& path, const HologramPoints& points, double wrpDistance,
                      PlyFormat format) {
    std::vector<double> z(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) z[i] = wrpDistance - points.depth[i];
    PlyWriter writer(points.size());
    writer.Comment("holo hologram-space points: metres, z = z_w - d'")
        .Comment(fmt::format("wrp_distance {}", wrpDistance))
        .Double("x", points.x)
        .Double("y", points.y)
        .Double("z", z)
        .Float("amplitude", points.amplitude)
        .Float("phase", points.phase)
        .Uchar("channel", points.channel);
    writer.Write(path, format);
}

}  // namespace holo
