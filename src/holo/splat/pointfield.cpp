#include "holo/splat/pointfield.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

#include "holo/core/slm.h"
#include "holo/project/assign_math.h"
#include "holo/util/error.h"
#include "holo/util/huge_pages.h"

namespace holo {
namespace {

void ValidateSettings(const PointFieldSettings& s) {
    if (!(s.wavelength > 0.0) || !std::isfinite(s.wavelength))
        ThrowInput("point field: wavelength = {} must be a positive length in metres", s.wavelength);
    if (!(s.pitch > 0.0) || !std::isfinite(s.pitch))
        ThrowInput("point field: pitch = {} must be a positive length in metres", s.pitch);
    if (s.wavelength >= 2.0 * s.pitch)
        ThrowInput(
            "point field: wavelength = {} is not below 2 * pitch = {}: the grating equation has no angle",
            s.wavelength, 2.0 * s.pitch);
    if (!(s.radiusScale > 0.0) || !std::isfinite(s.radiusScale))
        ThrowInput("point field: radius_scale = {} must be positive", s.radiusScale);
    if (s.tile.width < 1 || s.tile.height < 1 || s.tile.width > 4096 || s.tile.height > 4096)
        ThrowInput("point field: tile {} x {} must be 1 to 4096 pixels a side", s.tile.width, s.tile.height);
}

void ValidateGrid(const PointFieldSettings& s, const PlaneGeometry& grid, const ComplexPlane& plane) {
    HOLO_CHECK_MSG(plane.width == grid.width && plane.height == grid.height, "plane and grid sizes differ");
    HOLO_CHECK_MSG(std::abs(grid.pitch - s.pitch) <= 1e-12 * s.pitch,
                   "grid pitch differs from settings pitch");
}

// Indices of the points of `channel` (all when < 0), each checked.
std::vector<uint32_t> SelectPoints(const HologramPoints& points, int channel) {
    HOLO_CHECK(points.size() < (std::size_t(1) << 32));
    std::vector<uint32_t> selected;
    selected.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (channel >= 0 && points.channel[i] != channel) continue;
        CheckHologramPoint(points, i);
        selected.push_back(uint32_t(i));
    }
    return selected;
}

struct TileGrid {
    int width, height;  // pixels of one tile
    int columns, rows;  // tiles
};

// ForEachDiskTile (psf.h) on this grid's tiles.
template <class Visit>
void ForEachTile(const PreparedDisk& disk, const PlaneGeometry& grid, const TileGrid& tiles, Visit&& visit) {
    ForEachDiskTile(disk, grid.width, grid.height, tiles.width, tiles.height, tiles.columns,
                    std::forward<Visit>(visit));
}

}  // namespace

DiskOptics MakeDiskOptics(const PointFieldSettings& settings) {
    ValidateSettings(settings);
    return MakeDiskOptics(settings.wavelength, settings.pitch, settings.radiusScale, settings.inverseR,
                          settings.allowSeries, settings.amplitude == AmplitudeRule::Energy);
}

namespace {

// The tiled splat over prepared disks: `target[n]` names the plane disk n goes to. Disks are
// binned once by (tile, plane) (a counting sort; within a bin, disks stay in point order);
// each task owns whole tiles and accumulates every plane's disks of its tile in turn, then
// adds the tile onto that plane (disjoint pixels, no atomics, the same bytes for any thread
// count).
void SplatPrepared(const AlignedVector<PreparedDisk>& disks, const std::vector<uint8_t>& target,
                   const PointFieldSettings& settings, const PlaneGeometry& grid,
                   std::span<ComplexPlane* const> planes, KernelStats* stats) {
    const TileGrid tiles{settings.tile.width, settings.tile.height,
                         (grid.width + settings.tile.width - 1) / settings.tile.width,
                         (grid.height + settings.tile.height - 1) / settings.tile.height};
    const std::size_t tileCount = std::size_t(tiles.columns) * std::size_t(tiles.rows);
    const std::size_t planeCount = planes.size();
    // Bin b = tile * planeCount + plane: a tile's planes are neighbours, each its own list.
    const std::size_t binCount = tileCount * planeCount;
    std::vector<uint32_t> offsets(binCount + 1, 0);
    uint64_t binnedPoints = 0;
    for (std::size_t n = 0; n < disks.size(); ++n) {
        bool any = false;
        ForEachTile(disks[n], grid, tiles, [&](int tile) {
            ++offsets[std::size_t(tile) * planeCount + target[n] + 1];
            any = true;
        });
        binnedPoints += any;
    }
    for (std::size_t b = 0; b < binCount; ++b) offsets[b + 1] += offsets[b];
    static thread_local AlignedVector<uint32_t> binnedStore;  // reused across calls, as the disks
    AlignedVector<uint32_t>& binned = binnedStore;
    ResizeOnHugePages(binned, offsets[binCount]);
    {
        std::vector<uint32_t> cursor(offsets.begin(), offsets.end() - 1);
        for (std::size_t n = 0; n < disks.size(); ++n)
            ForEachTile(disks[n], grid, tiles, [&](int tile) {
                binned[cursor[std::size_t(tile) * planeCount + target[n]]++] = uint32_t(n);
            });
    }
    std::vector<uint32_t> busyTiles;
    for (std::size_t t = 0; t < tileCount; ++t)
        if (offsets[(t + 1) * planeCount] > offsets[t * planeCount]) busyTiles.push_back(uint32_t(t));

    std::vector<uint64_t> tileFragments(busyTiles.size(), 0);
    tbb::enumerable_thread_specific<TileAccumulator> scratch;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, busyTiles.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                          TileAccumulator& tile = scratch.local();
                          for (std::size_t n = range.begin(); n != range.end(); ++n) {
                              const uint32_t t = busyTiles[n];
                              const int tx = int(t % uint32_t(tiles.columns)),
                                        ty = int(t / uint32_t(tiles.columns));
                              const int column0 = tx * tiles.width, row0 = ty * tiles.height;
                              for (std::size_t k = 0; k < planeCount; ++k) {
                                  const std::size_t bin = std::size_t(t) * planeCount + k;
                                  const std::size_t planeDisks = offsets[bin + 1] - offsets[bin];
                                  if (planeDisks == 0) continue;
                                  tile.Reset(column0, row0, std::min(tiles.width, grid.width - column0),
                                             std::min(tiles.height, grid.height - row0));
                                  tileFragments[n] += AccumulateDisks(tile, disks.data(), binned.data() + offsets[bin],
                                                                      planeDisks, settings.trig, settings.inverseR);
                                  tile.AddTo(*planes[k]);
                              }
                          }
                      });

    if (stats) {
        stats->points += binnedPoints;
        stats->diskTiles += binned.size();
        stats->tiles += busyTiles.size();
        for (uint64_t f : tileFragments) stats->fragments += f;
    }
}

}  // namespace

void AddPointField(const HologramPoints& points, int channel, const PointFieldSettings& settings,
                   const PlaneGeometry& grid, ComplexPlane& plane, const uint16_t* segmentMasks,
                   KernelStats* stats) {
    const DiskOptics optics = MakeDiskOptics(settings);
    ValidateGrid(settings, grid, plane);
    const std::vector<uint32_t> selected = SelectPoints(points, channel);
    if (selected.empty() || grid.width == 0 || grid.height == 0) return;

    // Prepare: per point constants in double, independent of each other.
    static thread_local AlignedVector<PreparedDisk> diskStore;  // reused, as in AddPointFieldsOnPlanes
    AlignedVector<PreparedDisk>& disks = diskStore;
    ResizeOnHugePages(disks, selected.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, selected.size(), 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                          for (std::size_t n = range.begin(); n != range.end(); ++n) {
                              const uint32_t i = selected[n];
                              disks[n] = PrepareDisk(optics, grid, points.x[i], points.y[i],
                                                     points.depth[i] - settings.planeDepth,
                                                     points.amplitude[i], points.phase[i],
                                                     segmentMasks ? segmentMasks[i] : kAllSegments);
                          }
                      });
    ComplexPlane* planes[1] = {&plane};
    SplatPrepared(disks, std::vector<uint8_t>(disks.size(), 0), settings, grid, planes, stats);
}

void AddPointFieldsOnPlanes(const HologramPoints& points, const std::array<PointFieldSettings, kChannels>& settings,
                            const PlaneGeometry& grid, std::span<const double> planeDepths, const uint8_t* planeOf,
                            std::span<ComplexPlane* const> planes, const uint16_t* segmentMasks, KernelStats* stats) {
    const std::size_t planeCount = planeDepths.size();
    HOLO_CHECK(planeCount >= 1 && planes.size() == planeCount * kChannels && planeCount * kChannels <= 255);
    HOLO_CHECK(planeCount == 1 || planeOf != nullptr);
    std::array<DiskOptics, kChannels> optics;
    for (int c = 0; c < kChannels; ++c) {
        optics[c] = MakeDiskOptics(settings[c]);
        for (std::size_t k = 0; k < planeCount; ++k) ValidateGrid(settings[c], grid, *planes[k * kChannels + c]);
        HOLO_CHECK_MSG(settings[c].trig == settings[0].trig && settings[c].inverseR == settings[0].inverseR &&
                           settings[c].amplitude == settings[0].amplitude &&
                           settings[c].tile.width == settings[0].tile.width &&
                           settings[c].tile.height == settings[0].tile.height,
                       "channels must share trig, inverseR and tile shape");
    }
    const std::vector<uint32_t> all = SelectPoints(points, -1);
    if (all.empty() || grid.width == 0 || grid.height == 0) return;
    // Kept per thread across calls: at 4e6 points the disks are 600 MB, and faulting in fresh
    // pages every frame cost more than preparing them.
    // (References: a thread_local named inside the parallel lambdas would be each worker's own.)
    // Aligned storage: from 4 MiB on, 2 MiB pages (util/aligned.h). The tiles read the disks in
    // point order from all over the array; on 4 KiB pages each disk cost a TLB miss.
    static thread_local AlignedVector<PreparedDisk> diskStore;
    static thread_local std::vector<uint8_t> targetStore;
    AlignedVector<PreparedDisk>& disks = diskStore;
    std::vector<uint8_t>& target = targetStore;
    ResizeOnHugePages(disks, all.size());
    target.resize(all.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, all.size(), 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                          for (std::size_t i = range.begin(); i != range.end(); ++i) {
                              const int c = points.channel[i];
                              const std::size_t k = planeOf ? planeOf[i] : 0;
                              HOLO_CHECK(c >= 0 && c < kChannels && k < planeCount);
                              target[i] = uint8_t(k * kChannels + std::size_t(c));
                              disks[i] = PrepareDisk(optics[c], grid, points.x[i], points.y[i],
                                                     points.depth[i] - planeDepths[k], points.amplitude[i],
                                                     points.phase[i], segmentMasks ? segmentMasks[i] : kAllSegments);
                          }
                      });
    SplatPrepared(disks, target, settings[0], grid, planes, stats);
}

void AddPointFields(const HologramPoints& points, const std::array<PointFieldSettings, kChannels>& settings,
                    const PlaneGeometry& grid, std::array<ComplexPlane*, kChannels> planes,
                    const uint16_t* segmentMasks, KernelStats* stats) {
    const double depth[1] = {settings[0].planeDepth};
    AddPointFieldsOnPlanes(points, settings, grid, depth, nullptr, planes, segmentMasks, stats);
}

void AddPointFieldReference(const HologramPoints& points, int channel, const PointFieldSettings& settings,
                            const PlaneGeometry& grid, ComplexPlane& plane, const uint16_t* segmentMasks,
                            KernelStats* stats) {
    ValidateSettings(settings);
    ValidateGrid(settings, grid, plane);
    const std::vector<uint32_t> selected = SelectPoints(points, channel);
    const double lambda = settings.wavelength, p = settings.pitch;
    const double k = kTwoPi / lambda;
    const double sinThetaMax = lambda / (2.0 * p);
    const double tanThetaMax = std::tan(std::asin(sinThetaMax));
    const double segmentAngle = kTwoPi / kDiskSegments;
    // The paper's parabolas (section 3.4), as written there, with a floored modulo.
    auto mod2 = [](double v) { return v - 2.0 * std::floor(v / 2.0); };
    auto parabola = [](double v) { return 4.0 * v * (1.0 - std::abs(v)); };

    std::vector<std::complex<double>> sum(std::size_t(grid.width) * grid.height);
    uint64_t fragments = 0, touched = 0;
    for (uint32_t index : selected) {
        const double x = points.x[index], y = points.y[index];
        // Signed distance to the recording plane: a point beyond it (< 0) converges onto it,
        // pi + phi - k R, and its segments are seen turned by pi.
        const double signedDepth = points.depth[index] - settings.planeDepth;
        const double depth = std::abs(signedDepth), sign = signedDepth < 0.0 ? -1.0 : 1.0;
        const double phi = signedDepth < 0.0 ? points.phase[index] + kPi : points.phase[index];
        const uint16_t mask = segmentMasks ? segmentMasks[index] : kAllSegments;
        double rhoMax = DiskRadius(settings.radiusScale, depth, tanThetaMax);  // Eq. 5
        const double base = std::fmod(sign * k * depth + phi, kTwoPi);         // (+-k d' + phi) mod 2 pi
        double a = points.amplitude[index];
        if (settings.amplitude == AmplitudeRule::Energy) {
            // DESIGN.md "Colour and amplitude": energy a^2 whatever the disk, by direct count of
            // the pixel centres within rho_max over the unbounded grid (and of 1/R^2 with 1/R);
            // none covered: the disk reaches out to the nearest pixel centre.
            auto cover = [&](double rho) {
                double count = 0.0, inverseR2 = 0.0;
                const int ilo = int(std::floor(grid.ColumnOf(x) - rho / p)) - 1,
                          ihi = int(std::ceil(grid.ColumnOf(x) + rho / p)) + 1;
                const int jlo = int(std::floor(grid.RowOf(y) - rho / p)) - 1,
                          jhi = int(std::ceil(grid.RowOf(y) + rho / p)) + 1;
                for (int j = jlo; j <= jhi; ++j)
                    for (int i = ilo; i <= ihi; ++i) {
                        const double dx = grid.PixelX(i) - x, dy = grid.PixelY(j) - y;
                        const double rho2 = dx * dx + dy * dy;
                        if (rho2 > rho * rho) continue;
                        count += 1.0;
                        inverseR2 += 1.0 / std::max(rho2 + depth * depth, 0.25 * p * p);
                    }
                return std::pair{count, inverseR2};
            };
            auto [count, inverseR2] = cover(rhoMax);
            if (count == 0.0) {
                const double dx = grid.PixelX(std::nearbyint(grid.ColumnOf(x))) - x,
                             dy = grid.PixelY(std::nearbyint(grid.RowOf(y))) - y;
                rhoMax = std::sqrt(dx * dx + dy * dy) * (1.0 + 1e-9) + 1e-15;
                std::tie(count, inverseR2) = cover(rhoMax);
            }
            a *= settings.inverseR ? 1.0 / std::sqrt(inverseR2) : 1.0 / std::sqrt(count);
        }
        int i0, i1, j0, j1;
        if (!PixelRange(grid.ColumnOf(x), rhoMax / p, grid.width, i0, i1)) continue;
        if (!PixelRange(grid.RowOf(y), rhoMax / p, grid.height, j0, j1)) continue;
        bool any = false;
        for (int j = j0; j <= j1; ++j) {
            const double dy = grid.PixelY(j) - y;
            for (int i = i0; i <= i1; ++i) {
                const double dx = grid.PixelX(i) - x;
                const double rho2 = dx * dx + dy * dy;
                if (rho2 > rhoMax * rhoMax) continue;
                if (mask != kAllSegments) {
                    double angle = std::atan2(dy, dx) + (sign < 0.0 ? kPi : 0.0);
                    if (angle >= kTwoPi) angle -= kTwoPi;
                    if (angle < 0.0) angle += kTwoPi;
                    const int segment = std::min(kDiskSegments - 1, int(angle / segmentAngle));
                    if (!((mask >> segment) & 1)) continue;
                }
                // Eq. 6 without cancellation: k R = k d' + k rho^2 / (R + d').
                const double radius = std::sqrt(rho2 + depth * depth);
                const double phase = base + sign * k * rho2 / (radius + depth);
                const double amplitude = settings.inverseR ? a / std::max(radius, 0.5 * p) : a;
                double c, s;
                if (settings.trig == TrigMode::Fast) {
                    s = parabola(mod2(phase / kPi + 1.0) - 1.0);
                    c = parabola(mod2(phase / kPi - 0.5) - 1.0);
                } else {
                    c = std::cos(phase);
                    s = std::sin(phase);
                }
                sum[std::size_t(j) * grid.width + i] += amplitude * std::complex<double>(c, s);
                ++fragments;
                any = true;
            }
        }
        touched += any;
    }
    for (std::size_t n = 0; n < sum.size(); ++n)
        if (sum[n] != 0.0) plane.data[n] += Complex(float(sum[n].real()), float(sum[n].imag()));
    if (stats) {
        stats->points += touched;
        stats->fragments += fragments;
    }
}

void CheckHologramPoint(const HologramPoints& points, std::size_t i) {
    if (!std::isfinite(points.x[i]) || !std::isfinite(points.y[i]))
        ThrowInput("point {}: position ({}, {}) must be finite", i, points.x[i], points.y[i]);
    if (!(points.depth[i] >= 0.0) || !std::isfinite(points.depth[i]))
        ThrowInput("point {}: depth {} must be zero or positive (metres behind the WRP)", i, points.depth[i]);
    if (!std::isfinite(points.amplitude[i]) || !std::isfinite(points.phase[i]))
        ThrowInput("point {}: amplitude {} and phase {} must be finite", i, points.amplitude[i], points.phase[i]);
}

void CheckHologramPoints(const HologramPoints& points) {
    // In blocks on all cores, each the index of its first failing point; the lowest one throws.
    auto fails = [&](std::size_t i) {
        return !std::isfinite(points.x[i]) || !std::isfinite(points.y[i]) || !(points.depth[i] >= 0.0) ||
               !std::isfinite(points.depth[i]) || !std::isfinite(points.amplitude[i]) ||
               !std::isfinite(points.phase[i]) || points.channel[i] >= kChannels;
    };
    const std::size_t first = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, points.size(), 16384), points.size(),
        [&](const tbb::blocked_range<std::size_t>& range, std::size_t lowest) {
            for (std::size_t i = range.begin(); i != range.end() && i < lowest; ++i)
                if (fails(i)) return i;
            return lowest;
        },
        [](std::size_t a, std::size_t b) { return std::min(a, b); });
    if (first == points.size()) return;
    CheckHologramPoint(points, first);
    ThrowInput("point {}: channel {} must be 0, 1 or 2", first, int(points.channel[first]));
}

}  // namespace holo
