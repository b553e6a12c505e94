// Points in scene space, structure of arrays (DESIGN.md pipeline: scatter -> shade): what a
// scatterer produces and the shading stage completes. Point i is the same point in every
// array, and in the HologramPoints that assignment and projection make from it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "holo/util/aligned.h"

namespace holo {

struct ScenePoints {
    std::array<PointArray<float>, 3> position;  // scene space
    std::array<PointArray<float>, 3> normal;    // unit shading normal, on the side the point is seen from
    // Unit geometric (face) normal on the same side; zero where the maker had none (then the
    // shading normal stands in). Self-occlusion tests use it: the surface itself is flat.
    std::array<PointArray<float>, 3> geometricNormal;
    std::array<PointArray<float>, 3> albedo;    // linear RGB
    std::array<PointArray<float>, 3> radiance;  // linear RGB, set by Shade (or by the viewports scatterer)
    PointArray<float> ndcX, ndcY;               // the image position the sample was taken through
    PointArray<float> lensX, lensY;  // its lens sample: offset from the projection centre along right, up
    PointArray<float> viewDepth;     // (p - camera position) . forward
    // Monte Carlo weight 1 / (n pdf) relative to uniform sampling of the image: 1 for uniform
    // and stratified samples; foveated and luminance-driven (viewports) samples carry the
    // ratio, so that a point's expected intensity stays proportional to its radiance.
    PointArray<float> weight;
    bool shaded = false;  // radiance filled
    // The device's copy of these points (DeviceRays::PrimaryPoints; 0 for none): code that
    // changes the points on the host sets it to 0, so that the device reads them anew.
    uint64_t deviceCopy = 0;

    std::size_t size() const { return viewDepth.size(); }
    bool empty() const { return viewDepth.empty(); }
    void resize(std::size_t n) {
        for (int k = 0; k < 3; ++k)
            position[k].resize(n), normal[k].resize(n), geometricNormal[k].resize(n), albedo[k].resize(n),
                radiance[k].resize(n);
        ndcX.resize(n), ndcY.resize(n), lensX.resize(n), lensY.resize(n), viewDepth.resize(n),
            weight.resize(n, 1.0f);
    }
    // Copies point `from` of `source` into slot `to` (sizes must allow it).
    void CopyPoint(std::size_t to, const ScenePoints& source, std::size_t from) {
        for (int k = 0; k < 3; ++k) {
            position[k][to] = source.position[k][from];
            normal[k][to] = source.normal[k][from];
            geometricNormal[k][to] = source.geometricNormal[k][from];
            albedo[k][to] = source.albedo[k][from];
            radiance[k][to] = source.radiance[k][from];
        }
        ndcX[to] = source.ndcX[from], ndcY[to] = source.ndcY[from];
        lensX[to] = source.lensX[from], lensY[to] = source.lensY[from];
        viewDepth[to] = source.viewDepth[from], weight[to] = source.weight[from];
    }
};

}  // namespace holo
