// Optical fidelity end to end (DESIGN.md "Colour and amplitude", "Reconstruction and
// metrics"): brightness that does not depend on depth, and a colour balance that survives
// phase-only encoding, measured on reconstructions of rendered phase maps.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <memory>
#include <random>

#include "holo/core/slm.h"
#include "holo/encode/lut.h"
#include "holo/encode/phase.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/frame_backend.h"
#include "holo/pipeline/render.h"
#include "holo/pipeline/sources.h"
#include "holo/project/assign_math.h"
#include "holo/project/pipeline.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/scene/test_scenes.h"
#include "holo/util/config.h"

namespace holo {
namespace {

RunOptions Options(const std::vector<std::string>& settings) {
    Config config;
    for (const std::string& s : settings) config.Set(s);
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

// Renders `frames` frames from `source` and reconstructs them at the focus distances, each
// channel at its frame's power (or equal powers).
std::vector<RgbPlanes> RenderAndReconstruct(const RunOptions& options, PointSource source, int frames,
                                            const std::vector<double>& focus, bool hologramPower) {
    FrameRenderer renderer(options, std::move(source));
    ChannelFrames phases;
    std::vector<std::array<double, kChannels>> energy;
    const Lut lut = Lut::Linear();
    for (int f = 0; f < frames; ++f) {
        FrameResult result = renderer.Render(f, false);
        energy.push_back(result.energy);
        for (int c = 0; c < kChannels; ++c)
            phases[c].push_back(DecodePhase(result.levels[c], options.slm.width, options.slm.height, lut));
    }
    ReconstructOptions reconstruct;
    reconstruct.focus = focus;
    if (hologramPower) reconstruct.power = PowersFromEnergies(energy);
    return ReconstructFocalStack(phases, options.slm, reconstruct);
}

double Mean(const RealPlane& plane, int x0, int x1, int y0, int y1) {
    double sum = 0.0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) sum += plane.data[std::size_t(y) * plane.width + x];
    return sum / (double(x1 - x0) * (y1 - y0));
}

// A slanted wall of uniform radiance in hologram space: green points spread uniformly over
// the SLM and its guard band, d' rising linearly from 1 mm at the left edge to 8 mm at the
// right, new random phases each frame. The complex SLM field (what the recording planes and
// the propagation make, before phase-only encoding) is propagated to four focus depths through
// the range; the strip in focus (24 columns around x(d'_f), the middle 48 rows; 120000 points a frame
// keep the shot noise of the strip's ~3500 points under 2%) has the same
// brightness within 10%: measured max / min 1.06 (energy rule). The paper's constant
// amplitude makes the far strips brighter by (d'_f / d'_near)^2 = 5.4: measured 5.5. (After 8-bit
// phase-only encoding the unit amplitude flattens part of any envelope: energy 1.05, paper
// 1.16, recorded as properties; the encoding, not the amplitude rule, sets those.)
TEST(Fidelity, SlantedWallBrightnessIsUniformAlongItsDepth) {
    for (const char* rule : {"energy", "paper"}) {
        const RunOptions options = Options({"slm.width=320", "slm.height=256", "hologram.wrp_distance=0.010",
                                            fmt::format("hologram.amplitude=\"{}\"", rule)});
        const WrpLayout layout = ChooseWrpLayout(options);
        const double p = options.slm.pitch;
        const double halfGridX = 0.5 * layout.grid.width * p, halfGridY = 0.5 * layout.grid.height * p;
        const double halfSlm = 0.5 * options.slm.width * p;
        // d'(x) = 1 mm at x = -halfSlm to 8 mm at +halfSlm, clamped to [0.2, 9] mm beyond.
        auto depthAt = [&](double x) { return std::clamp(4.5e-3 + 3.5e-3 * x / halfSlm, 0.2e-3, 9e-3); };
        auto storage = std::make_shared<HologramPoints>();
        auto source = [&, storage](int frame, Stats&) {
            HologramPoints& points = *storage;
            points = HologramPoints();
            std::mt19937 rng(1234u + unsigned(frame));
            std::uniform_real_distribution<double> unit(0.0, 1.0);
            for (int i = 0; i < 120000; ++i) {
                const double x = (2.0 * unit(rng) - 1.0) * halfGridX, y = (2.0 * unit(rng) - 1.0) * halfGridY;
                points.push_back(x, y, depthAt(x), 1.0f, float(kTwoPi * unit(rng)), 1);
            }
            return SplatInput{&points, nullptr};
        };
        // d'_f from 3 to 7 mm: there the whole cone of each point (radius (z_w - d') tan(theta),
        // up to 90 pixels) lands on the SLM; nearer d' = 1 mm the SLM's edge clips it (a real
        // loss, not the amplitude rule's).
        const std::vector<double> strips{3e-3, 4.3e-3, 5.7e-3, 7e-3};
        std::vector<double> focus;
        for (double d : strips) focus.push_back(options.hologram.wrpDistance - d);
        const int w = options.slm.width, h = options.slm.height;
        std::vector<RealPlane> complexImages(strips.size(), RealPlane(w, h, 0.0f));
        FrameRenderer renderer(options, source);
        ChannelFrames phases;
        const Lut lut = Lut::Linear();
        for (int f = 0; f < 3; ++f) {
            FrameResult result = renderer.Render(f, true);
            phases[1].push_back(DecodePhase(result.levels[1], w, h, lut));
            for (std::size_t k = 0; k < focus.size(); ++k) {
                ComplexPlane image = SharedPropagator().Propagate(result.fields[1], options.slm.wavelengths[1],
                                                                  focus[k], p, Padding::Double, w, h);
                for (std::size_t n = 0; n < image.size(); ++n) complexImages[k].data[n] += std::norm(image.data[n]);
            }
        }
        ReconstructOptions reconstruct;
        reconstruct.focus = focus;
        const std::vector<RgbPlanes> phaseOnly = ReconstructFocalStack(phases, options.slm, reconstruct);
        auto ratioOf = [&](auto&& plane) {
            std::vector<double> brightness;
            for (std::size_t k = 0; k < strips.size(); ++k) {
                const double x = (strips[k] - 4.5e-3) / 3.5e-3 * halfSlm;  // where d' = d'_f
                const int column = int(std::lround(x / p + 0.5 * (w - 1)));
                brightness.push_back(Mean(plane(k), column - 12, column + 12, h / 2 - 24, h / 2 + 24));
            }
            return *std::max_element(brightness.begin(), brightness.end()) /
                   *std::min_element(brightness.begin(), brightness.end());
        };
        const double ratio = ratioOf([&](std::size_t k) -> const RealPlane& { return complexImages[k]; });
        const double phaseRatio = ratioOf([&](std::size_t k) -> const RealPlane& { return phaseOnly[k].channel[1]; });
        RecordProperty(fmt::format("max_over_min_{}", rule), std::to_string(ratio));
        RecordProperty(fmt::format("phase_only_max_over_min_{}", rule), std::to_string(phaseRatio));
        if (std::string(rule) == "energy")
            EXPECT_LT(ratio, 1.10) << "phase-only " << phaseRatio;
        else
            EXPECT_GT(ratio, 3.0) << "phase-only " << phaseRatio;
    }
}

// A scene's points and masks-free splatting, frame by frame (no occlusion: colour only).
PointSource SceneSource(std::shared_ptr<PointPipeline> pipeline) {
    auto frame = std::make_shared<FramePoints>();
    return [pipeline, frame](int f, Stats&) {
        pipeline->Frame(f, *frame);
        return SplatInput{&frame->hologram, nullptr};
    };
}

// The demo scene lit by one red point light, no ambient term: every point's radiance is red,
// so green and blue get no points; their holograms encode a flat phase, and at the hologram's
// channel powers they reconstruct black: green and blue means 0 (under 1% of red). With equal
// powers they come out about as bright as red (the fault: 1.14 times red as first reported).
TEST(Fidelity, RedOnlySceneReconstructsRedOnly) {
    const RunOptions options =
        Options({"slm.width=320", "slm.height=180", "render.points=6000", "render.occlusion=false",
                 "scene.ambient=[0,0,0]",
                 "scene.lights=[{type=\"point\",position=[0,2,2],color=[1,0,0],intensity=20}]"});
    auto pipeline = std::make_shared<PointPipeline>(options);
    const double focus = options.hologram.wrpDistance - 4e-3;
    for (bool hologramPower : {true, false}) {
        const RgbPlanes image = RenderAndReconstruct(options, SceneSource(pipeline), 2, {focus}, hologramPower)[0];
        const int w = options.slm.width, h = options.slm.height;
        const double r = Mean(image.channel[0], 0, w, 0, h), g = Mean(image.channel[1], 0, w, 0, h),
                     b = Mean(image.channel[2], 0, w, 0, h);
        ASSERT_GT(r, 0.0);
        if (hologramPower) {
            EXPECT_LT(g / r, 0.01);
            EXPECT_LT(b / r, 0.01);
        } else {
            EXPECT_GT(g / r, 0.5);  // the fault this guards against
        }
    }
}

// A grey scene (two grey walls, white light) reconstructs grey: channel means within 5% of
// each other at the hologram's powers (measured: largest / smallest 1.027).
TEST(Fidelity, GreySceneReconstructsGrey) {
    Scene scene;
    scene.source = "grey walls";
    const uint32_t grey = scene.AddMaterial({"grey", {0.5f, 0.5f, 0.5f}, -1});
    testing::AddQuad(scene, -1.5f, 0.2f, -1.0f, 1.0f, -3.0f, grey);
    testing::AddQuad(scene, -6.0f, 6.0f, -6.0f, 6.0f, -7.0f, grey);
    scene.camera = SceneCamera{{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 40.0};
    const RunOptions options = Options({"slm.width=320", "slm.height=180", "render.points=6000",
                                        "render.occlusion=false", "scene.ambient=[0.2,0.2,0.2]"});
    auto pipeline = std::make_shared<PointPipeline>(std::move(scene), options);
    const RgbPlanes image = RenderAndReconstruct(options, SceneSource(pipeline), 3,
                                                 {options.hologram.wrpDistance - 6e-3}, true)[0];
    const int w = options.slm.width, h = options.slm.height;
    double means[3];
    for (int c = 0; c < 3; ++c) means[c] = Mean(image.channel[c], 0, w, 0, h);
    const double ratio = *std::max_element(means, means + 3) / *std::min_element(means, means + 3);
    RecordProperty("grey_max_over_min", std::to_string(ratio));
    EXPECT_LT(ratio, 1.05) << means[0] << " " << means[1] << " " << means[2];
}

// The colour balance a backend that keeps its planes on a device reports (EstimateWrpEnergy,
// the points' incoherent sum) against the CPU's sum of |U|^2 over the WRPs, on the demo
// scene's points with their occlusion masks: within 3% per channel (measured 0.9% worst).
TEST(Fidelity, EstimatedWrpEnergyMatchesThePlanes) {
    const RunOptions options = Options({"slm.width=320", "slm.height=180", "render.points=20000"});
    const PointSource source = MakePointSource(options, "");
    FrameRenderer renderer(options, source);
    const FrameResult result = renderer.Render(0, false);
    Stats stats;
    const SplatInput input = source(0, stats);
    const std::array<double, kChannels> estimate = EstimateWrpEnergy(*input.points, input.segmentMasks, options);
    double worst = 0.0;
    for (int c = 0; c < kChannels; ++c) {
        ASSERT_GT(result.energy[c], 0.0);
        worst = std::max(worst, std::abs(estimate[c] / result.energy[c] - 1.0));
        EXPECT_NEAR(estimate[c] / result.energy[c], 1.0, 0.03) << c;
    }
    RecordProperty("estimate_worst", std::to_string(worst));
}

// EstimateWrpEnergy sums fixed blocks on all cores, in block order: against a plain serial sum
// of the same per-point terms (both rules, with and without masks) within 1e-12 relative
// (the order of the additions differs), and the same bits with one thread as with two.
TEST(Fidelity, EstimatedWrpEnergyIsTheSerialSumOnAnyThreadCount) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    HologramPoints points;
    std::vector<uint16_t> masks;
    for (int i = 0; i < 300000; ++i) {
        points.push_back(0.0, 0.0, unit(rng) * 9e-3, float(unit(rng)), 0.0f, uint8_t(i % 3));
        masks.push_back(uint16_t(rng()));
    }
    for (const char* rule : {"energy", "paper"}) {
        const RunOptions options = Options({fmt::format("hologram.amplitude=\"{}\"", rule), "hologram.inverse_r=true"});
        for (const uint16_t* m : {static_cast<const uint16_t*>(nullptr), static_cast<const uint16_t*>(masks.data())}) {
            std::array<double, kChannels> serial{};
            for (std::size_t i = 0; i < points.size(); ++i) {
                const int c = points.channel[i];
                double e = double(points.amplitude[i]) * double(points.amplitude[i]);
                if (std::string(rule) == "paper") {
                    const double p = options.slm.pitch;
                    const double rho = DiskRadius(options.hologram.radiusScale, points.depth[i], options.slm.TanThetaMax(c)) / p;
                    e *= kPi * rho * rho / std::max(points.depth[i] * points.depth[i], 0.25 * p * p);
                }
                if (m) e *= double(std::popcount(m[i])) / 16.0;
                serial[c] += e;
            }
            std::array<std::array<double, kChannels>, 2> parallel;
            for (int threads : {1, 2}) {
                tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
                parallel[threads - 1] = EstimateWrpEnergy(points, m, options);
            }
            for (int c = 0; c < kChannels; ++c) {
                EXPECT_NEAR(parallel[1][c] / serial[c], 1.0, 1e-12) << rule << " channel " << c;
                EXPECT_EQ(parallel[0][c], parallel[1][c]) << rule << " channel " << c;
            }
        }
    }
}

}  // namespace
}  // namespace holo
