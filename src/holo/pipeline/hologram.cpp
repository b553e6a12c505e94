#include "holo/pipeline/hologram.h"

#include <algorithm>
#include <cmath>

#include "holo/pipeline/recording_planes.h"
#include "holo/propagate/fft.h"
#include "holo/util/error.h"

namespace holo {
namespace {

// The smallest FFT-friendly size >= n whose difference to `base` is even.
int FriendlySameParity(int n, int base) {
    int m = FftFriendlySize(n);
    while ((m - base) % 2 != 0) m = FftFriendlySize(m + 1);
    return m;
}

}  // namespace

WrpLayout ChooseWrpLayout(const RunOptions& options) {
    const SlmSpec& slm = options.slm;
    WrpLayout layout;
    layout.guard = GuardBandPixels(slm, options.hologram.wrpDistance);
    layout.slmWidth = slm.width;
    layout.slmHeight = slm.height;
    int needW = slm.width + 2 * layout.guard, needH = slm.height + 2 * layout.guard;
    if (options.propagate.padding == Padding::Double) {
        needW = std::max(needW, 2 * slm.width);
        needH = std::max(needH, 2 * slm.height);
    }
    layout.grid.width = FriendlySameParity(needW, slm.width);
    layout.grid.height = FriendlySameParity(needH, slm.height);
    layout.grid.pitch = slm.pitch;
    layout.windowX = (layout.grid.width - slm.width) / 2;
    layout.windowY = (layout.grid.height - slm.height) / 2;
    return layout;
}

PointFieldSettings FieldSettings(const RunOptions& options, int channel) {
    PointFieldSettings settings;
    settings.wavelength = options.slm.wavelengths[channel];
    settings.pitch = options.slm.pitch;
    settings.radiusScale = options.hologram.radiusScale;
    settings.trig = options.hologram.trig;
    settings.inverseR = options.hologram.inverseR;
    settings.amplitude = options.hologram.amplitude;
    return settings;
}

void SplatChannel(const HologramPoints& points, int channel, const RunOptions& options, const WrpLayout& layout,
                  ComplexPlane& wrp, const uint16_t* segmentMasks, KernelStats* kernelStats) {
    HOLO_CHECK(wrp.width == layout.grid.width && wrp.height == layout.grid.height);
    AddPointField(points, channel, FieldSettings(options, channel), layout.grid, wrp, segmentMasks, kernelStats);
}

void SplatFrame(const HologramPoints& points, const RunOptions& options, const WrpLayout& layout,
                std::array<ComplexPlane, kChannels>& wrps, const uint16_t* segmentMasks, KernelStats* kernelStats) {
    std::array<PointFieldSettings, kChannels> settings;
    for (int c = 0; c < kChannels; ++c) {
        HOLO_CHECK(wrps[c].width == layout.grid.width && wrps[c].height == layout.grid.height);
        settings[c] = FieldSettings(options, c);
    }
    AddPointFields(points, settings, layout.grid, {&wrps[0], &wrps[1], &wrps[2]}, segmentMasks, kernelStats);
}

ComplexPlane SlmWindow(const ComplexPlane& wrp, const WrpLayout& layout) {
    return CropWindow(wrp, layout.windowX, layout.windowY, layout.slmWidth, layout.slmHeight);
}

void PropagateWrpToSlm(ComplexPlane& wrp, int channel, const RunOptions& options, AsmPropagator& propagator,
                       double planeDepth) {
    // DESIGN.md: the SLM field is the WRP field propagated by -z_w (by -(z_w - depth) from a
    // recording plane at z_w - depth).
    double wavelength = options.slm.wavelengths[channel], z = -(options.hologram.wrpDistance - planeDepth);
    if (options.propagate.padding != Padding::Linear) {
        propagator.PropagateInPlace(wrp, wavelength, z, options.slm.pitch);
        return;
    }
    // The WRP's own grid would wrap the kernel's tails onto the SLM window (docs/propagation.md
    // "Accuracy"): propagate on the larger grid of Padding::Linear and put the SLM window back
    // where ChooseWrpLayout has it (same centring, so the same pixel centres).
    // The grid is kept per thread: allocating its 84 MB (1920 x 1080) anew each time cost more
    // than the FFTs on the shared development machine (page faults).
    const SlmSpec& slm = options.slm;
    PaddedLayout fft =
        ChoosePaddedLayout(wrp.width, wrp.height, slm.width, slm.height, wavelength, std::abs(z), slm.pitch,
                           Padding::Linear);
    static thread_local ComplexPlane grid;
    if (grid.width != fft.gridWidth || grid.height != fft.gridHeight) grid = ComplexPlane(fft.gridWidth, fft.gridHeight);
    EmbedWindow(wrp, grid, fft.inX, fft.inY);
    propagator.PropagateInPlace(grid, wavelength, z, slm.pitch, nullptr, BandLimit::Matsushima,
                                TransferSampling::Refined);
    int x0 = (wrp.width - slm.width) / 2, y0 = (wrp.height - slm.height) / 2;
    for (int j = 0; j < slm.height; ++j)
        std::copy_n(&grid.data[std::size_t(j + fft.outY) * grid.width + fft.outX], slm.width,
                    &wrp.data[std::size_t(j + y0) * wrp.width + x0]);
}

WrpLayout SlmOnlyLayout(const RunOptions& options) {
    WrpLayout layout;
    layout.grid = PlaneGeometry{options.slm.width, options.slm.height, options.slm.pitch};
    layout.slmWidth = options.slm.width;
    layout.slmHeight = options.slm.height;
    return layout;
}

void SplatPlanes(const HologramPoints& points, const RunOptions& options, const PlaneGeometry& grid,
                 const std::vector<double>& planeDepths, std::vector<ComplexPlane>& planes,
                 const uint16_t* segmentMasks, KernelStats* kernelStats) {
    HOLO_CHECK(!planeDepths.empty() && planes.size() == planeDepths.size() * kChannels);
    std::array<PointFieldSettings, kChannels> settings;
    for (int c = 0; c < kChannels; ++c) settings[c] = FieldSettings(options, c);
    std::vector<ComplexPlane*> targets;
    for (ComplexPlane& plane : planes) {
        HOLO_CHECK(plane.width == grid.width && plane.height == grid.height);
        targets.push_back(&plane);
    }
    std::vector<uint8_t> planeOf;
    if (planeDepths.size() > 1) {
        RecordingPlanes layout;
        layout.depths = planeDepths;
        planeOf.resize(points.size());
        for (std::size_t i = 0; i < points.size(); ++i) planeOf[i] = uint8_t(layout.PlaneOf(points.depth[i]));
    }
    AddPointFieldsOnPlanes(points, settings, grid, planeDepths, planeOf.empty() ? nullptr : planeOf.data(), targets,
                           segmentMasks, kernelStats);
}

void PropagatePlanesToSlm(std::span<ComplexPlane* const> planes, const std::vector<double>& planeDepths, int channel,
                          const RunOptions& options, AsmPropagator& propagator) {
    HOLO_CHECK(!planes.empty() && planes.size() == planeDepths.size());
    if (planes.size() == 1) {
        PropagateWrpToSlm(*planes[0], channel, options, propagator, planeDepths[0]);
        return;
    }
    const SlmSpec& slm = options.slm;
    const double wavelength = slm.wavelengths[channel];
    ComplexPlane& wrp = *planes[0];
    const bool linear = options.propagate.padding == Padding::Linear;
    // Linear padding: each plane embedded in the larger grid (PropagateWrpToSlm); otherwise each
    // plane is transformed in place on its own grid. The spectra add up in `sum`, kept per thread.
    static thread_local ComplexPlane grid, sum;
    PaddedLayout fft{wrp.width, wrp.height, 0, 0, (wrp.width - slm.width) / 2, (wrp.height - slm.height) / 2};
    if (linear) {
        fft = ChoosePaddedLayout(wrp.width, wrp.height, slm.width, slm.height, wavelength,
                                 options.hologram.wrpDistance, slm.pitch, Padding::Linear);
        if (grid.width != fft.gridWidth || grid.height != fft.gridHeight)
            grid = ComplexPlane(fft.gridWidth, fft.gridHeight);
    }
    const TransferSampling sampling = SamplingFor(options.propagate.padding);
    for (std::size_t k = 0; k < planes.size(); ++k) {
        ComplexPlane& field = linear ? grid : *planes[k];
        if (linear) EmbedWindow(*planes[k], grid, fft.inX, fft.inY);
        propagator.Forward(field);
        propagator.AccumulateSpectrum(field, sum, wavelength, -(options.hologram.wrpDistance - planeDepths[k]),
                                      slm.pitch, sampling, k == 0);
    }
    propagator.Backward(sum);
    const int x0 = (wrp.width - slm.width) / 2, y0 = (wrp.height - slm.height) / 2;
    for (int j = 0; j < slm.height; ++j)
        std::copy_n(&sum.data[std::size_t(j + fft.outY) * sum.width + fft.outX], slm.width,
                    &wrp.data[std::size_t(j + y0) * wrp.width + x0]);
}

ComplexPlane ChannelSlmField(const HologramPoints& points, int channel, const RunOptions& options,
                             const RecordingPlanes& planes, KernelStats* kernelStats, AsmPropagator& propagator) {
    PointFieldSettings settings = FieldSettings(options, channel);
    if (planes.onSlm) {
        const WrpLayout slm = SlmOnlyLayout(options);
        ComplexPlane field(slm.grid.width, slm.grid.height);
        settings.planeDepth = options.hologram.wrpDistance;
        AddPointField(points, channel, settings, slm.grid, field, nullptr, kernelStats);
        return field;
    }
    const WrpLayout layout = ChooseWrpLayout(options);
    const std::size_t count = planes.depths.size();
    // One plane takes the points as they are; several take a copy of each slab's points.
    std::vector<HologramPoints> slabs(count > 1 ? count : 0);
    for (std::size_t i = 0; count > 1 && i < points.size(); ++i)
        if (points.channel[i] == channel) slabs[std::size_t(planes.PlaneOf(points.depth[i]))].append(points, i, i + 1);
    std::vector<ComplexPlane> wrps(count);
    std::vector<ComplexPlane*> targets;
    for (std::size_t k = 0; k < count; ++k) {
        wrps[k] = ComplexPlane(layout.grid.width, layout.grid.height);
        settings.planeDepth = planes.depths[k];
        AddPointField(count > 1 ? slabs[k] : points, channel, settings, layout.grid, wrps[k], nullptr, kernelStats);
        targets.push_back(&wrps[k]);
    }
    PropagatePlanesToSlm(targets, planes.depths, channel, options, propagator);
    return SlmWindow(wrps[0], layout);
}

ComplexPlane WrpToSlm(ComplexPlane& wrp, int channel, const RunOptions& options, const WrpLayout& layout,
                      AsmPropagator& propagator) {
    PropagateWrpToSlm(wrp, channel, options, propagator);
    return SlmWindow(wrp, layout);
}

int ParseChannel(const std::string& text, const std::string& key) {
    if (text == "r" || text == "0") return 0;
    if (text == "g" || text == "1") return 1;
    if (text == "b" || text == "2") return 2;
    ThrowInput("{} {}: expected r, g or b", key, text);
}

}  // namespace holo
