#include "holo/pipeline/recording_planes.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <limits>

#include "holo/core/slm.h"
#include "holo/pipeline/hologram.h"
#include "holo/propagate/asm.h"
#include "holo/io/file.h"
#include "holo/util/error.h"
#include "holo/util/json.h"

namespace holo {

int RecordingPlanes::PlaneOf(double depth) const {
    // depths increase: the first plane whose midpoint with the next lies beyond the point.
    int k = 0;
    while (k + 1 < int(depths.size()) && depth > 0.5 * (depths[k] + depths[k + 1])) ++k;
    return k;
}

int MostRecordingPlanes(const RunOptions& options) {
    const HologramOptions& h = options.hologram;
    switch (h.wrp) {
        case WrpMode::Paper:
            return 1;
        case WrpMode::Count:
            return std::max(h.wrpCount, 1);
        case WrpMode::Auto:
            break;
    }
    // "auto" chooses from the first frame's points; until then one plane, and the frame
    // renderer checks the layout it chose before its planes exist (FrameRenderer).
    return 1;
}

RecordingPlanes PaperPlanes() { return RecordingPlanes{}; }

RecordingPlanes SlmPlane(double wrpDistance) {
    RecordingPlanes planes;
    planes.depths = {wrpDistance};
    planes.onSlm = true;
    return planes;
}

namespace {

// Fragments per squared metre of |d' - depth| for a point of channel c: pi (r tan(theta_c) / p)^2.
double FragmentsPerSquareMetre(const RunOptions& options, int c) {
    const double t = options.hologram.radiusScale * options.slm.TanThetaMax(c) / options.slm.pitch;
    return kPi * t * t;
}

double NLogN(double n) { return n * std::log2(std::max(n, 2.0)); }

}  // namespace

namespace {
std::string CostsPath(const RunOptions& options) {
    const std::string dir = ResolveCacheDirectory(options.propagate.cacheDir);
    return dir.empty() ? std::string() : (std::filesystem::path(dir) / "frame_costs.json").string();
}
}  // namespace

UnitCosts MachineUnitCosts(const RunOptions& options) {
    UnitCosts unit = BuiltinUnitCosts(options.propagate.fftPlanner);
    const std::string path = CostsPath(options);
    std::error_code ec;
    if (path.empty() || !std::filesystem::exists(path, ec)) return unit;
    try {
        const std::vector<uint8_t> bytes = ReadFileBytes(path, std::size_t(1) << 16);
        const Json doc = Json::Parse(std::string(bytes.begin(), bytes.end()), path);
        UnitCosts read = unit;
        for (auto [key, value] : {std::pair{"fragment_seconds", &read.fragment}, std::pair{"point_seconds", &read.point},
                                  std::pair{"fft_seconds_per_n_log2_n", &read.fft},
                                  std::pair{"pass_seconds_per_value", &read.pass}}) {
            const Json* v = doc.Find(key);
            if (!v || !v->IsNumber() || !(v->AsDouble() > 0.0) || !std::isfinite(v->AsDouble())) return unit;
            *value = v->AsDouble();
        }
        read.measured = true;
        return read;
    } catch (const InputError&) {
        return unit;  // costs only steer the layout: a damaged file is not an error
    }
}

bool SaveUnitCosts(const RunOptions& options, const UnitCosts& costs) {
    const std::string path = CostsPath(options);
    if (path.empty()) return false;
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    Json doc = Json::MakeObject();
    doc["format"] = "holo frame costs";
    doc["fragment_seconds"] = costs.fragment;
    doc["point_seconds"] = costs.point;
    doc["fft_seconds_per_n_log2_n"] = costs.fft;
    doc["pass_seconds_per_value"] = costs.pass;
    WriteFileAtomically(path, [&](AtomicFile& file) { file.Write(doc.Dump() + "\n"); });
    return true;
}

FrameCosts DefaultFrameCosts(const RunOptions& options) { return FrameCostsFrom(options, MachineUnitCosts(options)); }

UnitCosts BuiltinUnitCosts(FftPlanner planner) {
    UnitCosts unit;
    // FFTW_ESTIMATE's plans (the default, docs/propagation.md "FFT plans") ran 1.87x slower
    // than measured ones on the linear padding's 4200 x 2500 grid: 109 ms against 58 ms a
    // forward and inverse pair on the idle machine.
    unit.fft = planner == FftPlanner::Estimate ? 0.22e-9 : 0.12e-9;
    return unit;
}

FrameCosts FrameCostsFrom(const RunOptions& options, const UnitCosts& unit) {
    const WrpLayout layout = ChooseWrpLayout(options);
    const double wrp = double(layout.grid.width) * layout.grid.height;
    double fft = wrp;
    if (options.propagate.padding == Padding::Linear) {
        const PaddedLayout padded =
            ChoosePaddedLayout(layout.grid.width, layout.grid.height, options.slm.width, options.slm.height,
                               options.slm.wavelengths[0], options.hologram.wrpDistance, options.slm.pitch,
                               Padding::Linear);
        fft = double(padded.gridWidth) * padded.gridHeight;
    }
    const double slm = double(options.slm.width) * options.slm.height;
    FrameCosts costs;
    costs.fragment = unit.fragment;
    costs.point = unit.point;
    // Clear the plane, embed it in the transform's grid (linear padding), forward transform,
    // product with H added into the sum.
    costs.plane = unit.pass * wrp + (fft > wrp ? unit.pass * fft : 0.0) + unit.fft * NLogN(fft) + 2.0 * unit.pass * fft;
    costs.inverse = unit.fft * NLogN(fft) + unit.pass * slm;
    costs.slmPlane = unit.pass * slm;
    const double transferBytes = fft * double(sizeof(Complex)) * kChannels;
    costs.maxPlanes = std::clamp(int(double(AsmSettings{}.transferCacheBytes) / transferBytes), 1, kMaxRecordingPlanes);
    return costs;
}

double ExpectedFragments(const RunOptions& options, const HologramPoints& points, const RecordingPlanes& planes) {
    std::array<double, kChannels> perSquare{};
    for (int c = 0; c < kChannels; ++c) perSquare[c] = FragmentsPerSquareMetre(options, c);
    double fragments = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const int c = points.channel[i];
        if (c < 0 || c >= kChannels) continue;
        const double d = points.depth[i] - planes.depths[std::size_t(planes.PlaneOf(points.depth[i]))];
        fragments += std::max(1.0, perSquare[c] * d * d);
    }
    return fragments;
}

double ModelledSeconds(const RunOptions& options, const HologramPoints& points, const RecordingPlanes& planes,
                       const FrameCosts& costs) {
    const double splat = costs.fragment * ExpectedFragments(options, points, planes) + costs.point * double(points.size());
    if (planes.onSlm) return splat + kChannels * costs.slmPlane;
    return splat + kChannels * (planes.Count() * costs.plane + costs.inverse);
}

namespace {

// The depth histogram the layout is chosen from: per bin the sums of w, w d', w d'^2 with w the
// fragments per squared metre of the point's channel.
struct DepthHistogram {
    double lo = 0.0, width = 1.0;
    std::vector<double> w, wd, wdd;
};

constexpr int kHistogramBins = 512;

DepthHistogram MakeHistogram(const RunOptions& options, const HologramPoints& points) {
    DepthHistogram h;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double d : points.depth) lo = std::min(lo, d), hi = std::max(hi, d);
    if (!(hi >= lo)) lo = hi = 0.0;
    h.lo = lo;
    h.width = std::max(hi - lo, 1e-12) / kHistogramBins;
    h.w.assign(kHistogramBins, 0.0), h.wd = h.w, h.wdd = h.w;
    std::array<double, kChannels> perSquare{};
    for (int c = 0; c < kChannels; ++c) perSquare[c] = FragmentsPerSquareMetre(options, c);
    for (std::size_t i = 0; i < points.size(); ++i) {
        const int c = points.channel[i];
        if (c < 0 || c >= kChannels) continue;
        const double d = points.depth[i];
        const int b = std::clamp(int((d - lo) / h.width), 0, kHistogramBins - 1);
        h.w[b] += perSquare[c];
        h.wd[b] += perSquare[c] * d;
        h.wdd[b] += perSquare[c] * d * d;
    }
    return h;
}

}  // namespace

std::vector<RecordingPlanes> FewestFragmentLayouts(const RunOptions& options, const HologramPoints& points,
                                                   int maxCount) {
    HOLO_CHECK(maxCount >= 1 && maxCount <= kMaxRecordingPlanes);
    const DepthHistogram h = MakeHistogram(options, points);
    const int n = kHistogramBins;
    // Prefix sums; cost(a, b) = sum over bins [a, b) of w (d' - mean)^2 = Q - S^2 / W.
    std::vector<double> W(n + 1, 0.0), S(n + 1, 0.0), Q(n + 1, 0.0);
    for (int b = 0; b < n; ++b) W[b + 1] = W[b] + h.w[b], S[b + 1] = S[b] + h.wd[b], Q[b + 1] = Q[b] + h.wdd[b];
    auto cost = [&](int a, int b) {
        const double w = W[b] - W[a];
        if (w <= 0.0) return 0.0;
        const double s = S[b] - S[a];
        return std::max(0.0, (Q[b] - Q[a]) - s * s / w);
    };
    const double inf = std::numeric_limits<double>::infinity();
    // best[k][b]: the least cost of the first b bins on k planes; from[k][b] where the last starts.
    std::vector<std::vector<double>> best(maxCount + 1, std::vector<double>(n + 1, inf));
    std::vector<std::vector<int>> from(maxCount + 1, std::vector<int>(n + 1, 0));
    best[0][0] = 0.0;
    for (int k = 1; k <= maxCount; ++k)
        for (int b = 1; b <= n; ++b)
            for (int a = k - 1; a < b; ++a) {
                if (best[k - 1][a] == inf) continue;
                const double c = best[k - 1][a] + cost(a, b);
                if (c < best[k][b]) best[k][b] = c, from[k][b] = a;
            }
    std::vector<RecordingPlanes> layouts;
    for (int count = 1; count <= maxCount; ++count) {
        // Walk back; a slab without points gets no plane.
        std::vector<double> depths;
        for (int k = count, b = n; k >= 1; --k) {
            const int a = from[k][b];
            const double w = W[b] - W[a];
            if (w > 0.0) depths.push_back((S[b] - S[a]) / w);
            b = a;
        }
        std::sort(depths.begin(), depths.end());
        RecordingPlanes planes;
        if (!depths.empty()) {
            // On a lattice of 1 um, within [0, z_w], distinct: holo.toml's depths read back exactly.
            planes.depths.clear();
            for (double d : depths) {
                d = std::clamp(std::round(d * 1e6) / 1e6, 0.0, options.hologram.wrpDistance);
                if (planes.depths.empty() || d > planes.depths.back()) planes.depths.push_back(d);
            }
        }
        layouts.push_back(std::move(planes));
    }
    return layouts;
}

RecordingPlanes FewestFragmentPlanes(const RunOptions& options, const HologramPoints& points, int count) {
    return FewestFragmentLayouts(options, points, count).back();
}

bool PlanesNeedPoints(const RunOptions& options) {
    const HologramOptions& h = options.hologram;
    switch (h.wrp) {
        case WrpMode::Paper:
            return false;
        case WrpMode::Count:
            return h.wrpCount != 0 && h.wrpDepths.empty();
        case WrpMode::Auto:
            return h.amplitude != AmplitudeRule::Paper && options.render.backend == RenderBackend::Cpu;
    }
    return true;
}

RecordingPlanes ChooseRecordingPlanes(const RunOptions& options, const HologramPoints& points,
                                      const FrameCosts& costs) {
    const HologramOptions& h = options.hologram;
    switch (h.wrp) {
        case WrpMode::Paper:
            return PaperPlanes();
        case WrpMode::Count: {
            if (h.wrpCount == 0) return SlmPlane(h.wrpDistance);
            if (!h.wrpDepths.empty()) {
                RecordingPlanes planes;
                planes.depths = h.wrpDepths;
                return planes;
            }
            return FewestFragmentPlanes(options, points, h.wrpCount);
        }
        case WrpMode::Auto:
            // The paper's constant amplitude makes a disk's field grow with its distance to the
            // plane: its reproduction keeps the paper's plane.
            if (h.amplitude == AmplitudeRule::Paper) return PaperPlanes();
            // The cost model's unit costs are the CPU's: on Vulkan the paper's plane (docs/gpu.md).
            if (options.render.backend != RenderBackend::Cpu) return PaperPlanes();
            break;
    }
    RecordingPlanes bestPlanes = SlmPlane(h.wrpDistance);
    double bestSeconds = ModelledSeconds(options, points, bestPlanes, costs);
    std::vector<RecordingPlanes> layouts =
        FewestFragmentLayouts(options, points, std::clamp(costs.maxPlanes, 1, kMaxRecordingPlanes));
    for (std::size_t k = 0; k < layouts.size(); ++k) {
        if (layouts[k].Count() < int(k) + 1) break;  // fewer distinct depths than planes: no gain beyond
        const double seconds = ModelledSeconds(options, points, layouts[k], costs);
        if (seconds < bestSeconds) bestSeconds = seconds, bestPlanes = std::move(layouts[k]);
    }
    return bestPlanes;
}

std::string DescribePlanes(const RecordingPlanes& planes) {
    if (planes.onSlm) return "0 planes: straight onto the SLM";
    std::string depths;
    for (double d : planes.depths) depths += fmt::format("{}{:.3f}", depths.empty() ? "" : ", ", d * 1e3);
    return fmt::format("{} plane{} at d' = {} mm", planes.Count(), planes.Count() == 1 ? "" : "s", depths);
}

RunOptions WithPlanes(RunOptions options, const RecordingPlanes& planes) {
    options.hologram.wrp = WrpMode::Count;
    options.hologram.wrpCount = planes.Count();
    options.hologram.wrpDepths = planes.onSlm ? std::vector<double>{} : planes.depths;
    return options;
}

}  // namespace holo
