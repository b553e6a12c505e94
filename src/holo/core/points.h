// Hologram-space points, structure of arrays (DESIGN.md "Units and coordinates"):
// (x, y) on the SLM/WRP plane in metres, depth d' >= 0 behind the WRP (the point sits at
// z = z_w - d'), amplitude a_i, phase phi_i in radians, colour channel 0/1/2 (r, g, b).
// Positions and depths are double: k d' reaches 1e5 rad, so the per-point phase constant
// is computed in double and reduced before the float kernels use it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "holo/util/aligned.h"

namespace holo {

struct HologramPoints {
    PointArray<double> x, y, depth;
    PointArray<float> amplitude, phase;
    PointArray<uint8_t> channel;

    std::size_t size() const { return x.size(); }
    bool empty() const { return x.empty(); }
    void resize(std::size_t n) {
        x.resize(n), y.resize(n), depth.resize(n), amplitude.resize(n), phase.resize(n), channel.resize(n);
    }
    void reserve(std::size_t n) {
        x.reserve(n), y.reserve(n), depth.reserve(n), amplitude.reserve(n), phase.reserve(n), channel.reserve(n);
    }
    void push_back(double px, double py, double d, float a, float phi, uint8_t c) {
        x.push_back(px), y.push_back(py), depth.push_back(d), amplitude.push_back(a), phase.push_back(phi),
            channel.push_back(c);
    }
    void append(const HologramPoints& other, std::size_t begin, std::size_t end) {
        x.insert(x.end(), other.x.begin() + begin, other.x.begin() + end);
        y.insert(y.end(), other.y.begin() + begin, other.y.begin() + end);
        depth.insert(depth.end(), other.depth.begin() + begin, other.depth.begin() + end);
        amplitude.insert(amplitude.end(), other.amplitude.begin() + begin, other.amplitude.begin() + end);
        phase.insert(phase.end(), other.phase.begin() + begin, other.phase.begin() + end);
        channel.insert(channel.end(), other.channel.begin() + begin, other.channel.begin() + end);
    }
};

// The centred grid of a plane parallel to the SLM: pixel (i, j) has its centre at
// x = (i - (W-1)/2) p, y = ((H-1)/2 - j) p. The SLM itself, and the WRP (the SLM grid plus
// a guard band on each side) share the optical axis.
struct PlaneGeometry {
    int width = 0;
    int height = 0;
    double pitch = 0.0;

    double PixelX(double i) const { return (i - 0.5 * (width - 1)) * pitch; }
    double PixelY(double j) const { return (0.5 * (height - 1) - j) * pitch; }
    double ColumnOf(double x) const { return x / pitch + 0.5 * (width - 1); }
    double RowOf(double y) const { return 0.5 * (height - 1) - y / pitch; }
};

}  // namespace holo
