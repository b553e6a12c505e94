#include "holo/pipeline/hologram.h"

#include <algorithm>
#include <cmath>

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

void PropagateWrpToSlm(ComplexPlane& wrp, int channel, const RunOptions& options, AsmPropagator& propagator) {
    // DESIGN.md: the SLM field is the WRP field propagated by -z_w.
    double wavelength = options.slm.wavelengths[channel], z = -options.hologram.wrpDistance;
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
