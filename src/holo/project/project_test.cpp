#include "holo/project/project.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "holo/project/assign_math.h"
#include "holo/project/bench.h"
#include "holo/project/pipeline.h"
#include "holo/util/config.h"
#include "holo/util/random.h"

namespace holo {
namespace {

RunOptions Defaults() {
    Config config;
    return ParseRunOptions(config);
}

TEST(ProjectDepth, Eq4MonotoneExactAtTheEndsConstantBeyond) {
    const double dNear = 0.1, dFar = 10.0, dMin = 0.001, dMax = 0.009;
    EXPECT_EQ(RemapDepth(dNear, dNear, dFar, dMin, dMax), dMin);
    EXPECT_EQ(RemapDepth(dFar, dNear, dFar, dMin, dMax), dMax);
    EXPECT_EQ(RemapDepth(0.01, dNear, dFar, dMin, dMax), dMin);  // nearer than d_near
    for (double d : {10.0001, 11.0, 100.0, 1e9}) EXPECT_EQ(RemapDepth(d, dNear, dFar, dMin, dMax), dMax);
    // Midpoint: S(1/2) = 1/2.
    EXPECT_DOUBLE_EQ(RemapDepth(0.5 * (dNear + dFar), dNear, dFar, dMin, dMax), 0.5 * (dMin + dMax));
    // S(t) = t^2 (3 - 2t) at t = 0.25: 0.15625.
    EXPECT_NEAR(RemapDepth(dNear + 0.25 * (dFar - dNear), dNear, dFar, dMin, dMax),
                dMin + 0.15625 * (dMax - dMin), 1e-15);
    double previous = -1.0;
    for (int k = 0; k <= 10000; ++k) {
        double d = dNear + (dFar - dNear) * k / 10000.0;
        double remapped = RemapDepth(d, dNear, dFar, dMin, dMax);
        ASSERT_GT(remapped, previous) << d;  // strictly increasing inside [d_near, d_far]
        previous = remapped;
    }
}

// Eq. 5 with the Luna's pitch 4.5 um: tan(asin(lambda / 2p)) per wavelength, computed here
// independently (Python math): r 0.0710677, g 0.0578745, b 0.0500626, to 7 digits.
TEST(ProjectDiskRadius, Eq5PerChannelWavelength) {
    RunOptions options = Defaults();
    options.hologram.radiusScale = 0.5;
    options.render.pointPhase = PointPhase::Zero;
    options.scene.dNear = 1.0, options.scene.dFar = 9.0;
    FramePoints frame;
    frame.camera = LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0, 16.0 / 9.0, 0.07);
    frame.scene.resize(3);
    for (int i = 0; i < 3; ++i) {
        frame.scene.position[2][i] = -5.0f;  // d = 5: t = 0.5, d' = 4.5 mm
        frame.scene.radiance[i][i] = 1.0f;   // point i is pure channel i
    }
    frame.scene.shaded = true;
    AssignAndProject(frame, options);
    const double tangent[3] = {0.0710677, 0.0578745, 0.0500626};
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(frame.hologram.channel[i], i);
        EXPECT_NEAR(frame.hologram.depth[i], 0.0045, 1e-9);
        EXPECT_NEAR(frame.diskRadius[i], 0.5 * 0.0045 * tangent[i], 0.5 * 0.0045 * 1e-6) << i;  // 7 digits
        double lambda = options.slm.wavelengths[i];
        EXPECT_DOUBLE_EQ(frame.diskRadius[i],
                         0.5 * frame.hologram.depth[i] * std::tan(std::asin(lambda / (2 * 4.5e-6))));
        EXPECT_EQ(frame.hologram.phase[i], 0.0f);
    }
}

TEST(ProjectNdc, HologramXyFromPinholeNdc) {
    RunOptions options = Defaults();
    FramePoints frame;
    frame.camera = LookAtCamera({1, 2, 3}, {1, 2, 2}, {0, 1, 0}, 30.0, 16.0 / 9.0, 0.07);
    const double tanY = std::tan(15.0 * kPi / 180.0), tanX = tanY * 16.0 / 9.0;
    // A point at depth 4 with NDC (0.5, -0.25) as seen from the centre.
    frame.scene.resize(1);
    frame.scene.position[0][0] = float(1 + 0.5 * tanX * 4);
    frame.scene.position[1][0] = float(2 - 0.25 * tanY * 4);
    frame.scene.position[2][0] = float(3 - 4);
    frame.scene.radiance[1][0] = 1.0f;
    frame.scene.shaded = true;
    AssignAndProject(frame, options);
    EXPECT_NEAR(frame.hologram.x[0], 0.5 * 1920 * 4.5e-6 / 2, 1e-9);    // x = x_ndc W p / 2
    EXPECT_NEAR(frame.hologram.y[0], -0.25 * 1080 * 4.5e-6 / 2, 1e-9);  // y = y_ndc H p / 2
    EXPECT_DOUBLE_EQ(HologramZ(options.hologram.wrpDistance, frame.hologram.depth[0]),
                     0.01 - frame.hologram.depth[0]);
}

// Points of known colour c = (0.2, 0.5, 0.3) x 2: channel shares against p = (0.2, 0.5, 0.3),
// chi-square with 2 degrees of freedom below 13.8 (99.9th percentile), 300000 points.
// Measured: 6.32. The mean of a^2 per channel over all points, sum over points of a^2 [k = c]
// / n, estimates p_k a^2 = c_k: within 1 % of c_k (measured within 0.2 %).
TEST(AssignChannel, SharesFollowRadianceAndIntensityIsProportional) {
    RunOptions options = Defaults();
    constexpr int kPoints = 300000;
    FramePoints frame;
    frame.frame = 2;
    frame.camera = LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0, 16.0 / 9.0, 0.07);
    frame.scene.resize(kPoints);
    const float colour[3] = {0.4f, 1.0f, 0.6f};
    for (int i = 0; i < kPoints; ++i) {
        frame.scene.position[2][i] = -3.0f;
        for (int c = 0; c < 3; ++c) frame.scene.radiance[c][i] = colour[c];
    }
    frame.scene.shaded = true;
    AssignAndProject(frame, options);
    double counts[3] = {0, 0, 0}, intensity[3] = {0, 0, 0};
    for (int i = 0; i < kPoints; ++i) {
        int k = frame.hologram.channel[i];
        counts[k] += 1;
        intensity[k] += double(frame.hologram.amplitude[i]) * frame.hologram.amplitude[i];
    }
    double chi2 = 0.0;
    for (int k = 0; k < 3; ++k) {
        double expected = kPoints * colour[k] / 2.0;
        chi2 += (counts[k] - expected) * (counts[k] - expected) / expected;
        EXPECT_NEAR(intensity[k] / kPoints, colour[k], 0.01 * colour[k]) << k;
    }
    EXPECT_LT(chi2, 13.8);
    RecordProperty("chi2", std::to_string(chi2));
    // a = sqrt(c0 + c1 + c2) for weight 1.
    EXPECT_FLOAT_EQ(frame.hologram.amplitude[0], std::sqrt(2.0f));
}

TEST(AssignChannel, Eq3Thresholds) {
    EXPECT_EQ(ChooseChannel(1, 1, 2, 0.0), 0);
    EXPECT_EQ(ChooseChannel(1, 1, 2, 0.2499), 0);
    EXPECT_EQ(ChooseChannel(1, 1, 2, 0.25), 1);
    EXPECT_EQ(ChooseChannel(1, 1, 2, 0.4999), 1);
    EXPECT_EQ(ChooseChannel(1, 1, 2, 0.5), 2);
    EXPECT_EQ(ChooseChannel(1, 0, 0, 0.999), 0);  // pure red is always red
    EXPECT_EQ(ChooseChannel(0, 0, 1, 0.0), 2);
    EXPECT_EQ(PointAmplitude(0, 0, 0, 1), 0.0f);
    EXPECT_FLOAT_EQ(PointAmplitude(1, 2, 1, 0.25f), 1.0f);
}

// Random phases: uniform on [0, 2 pi), chi-square over 20 bins below 43.8 (99.9th
// percentile, 19 degrees of freedom). Measured: 13.67.
TEST(ProjectPhase, RandomPhaseIsUniform) {
    RunOptions options = Defaults();
    FramePoints frame;
    frame.camera = LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0, 16.0 / 9.0, 0.07);
    frame.scene.resize(100000);
    for (std::size_t i = 0; i < frame.scene.size(); ++i)
        frame.scene.position[2][i] = -2.0f, frame.scene.radiance[0][i] = 1.0f;
    frame.scene.shaded = true;
    AssignAndProject(frame, options);
    std::vector<double> bins(20, 0.0);
    for (float phi : frame.hologram.phase) {
        ASSERT_GE(phi, 0.0f);
        ASSERT_LE(phi, float(kTwoPi));
        bins[std::min(19, int(phi / kTwoPi * 20))] += 1;
    }
    double chi2 = 0.0;
    for (double b : bins) chi2 += (b - 5000) * (b - 5000) / 5000;
    EXPECT_LT(chi2, 43.8);
    RecordProperty("chi2", std::to_string(chi2));
}

// The whole scene-to-points path on the demo scene: same bytes on 1 and 2 threads.
TEST(ProjectPipeline, DemoSceneIndependentOfThreadCount) {
    RunOptions options = Defaults();
    options.render.points = 20000;
    options.render.threads = 1;
    PointPipeline one(options, LoadOptions{false});
    options.render.threads = 2;
    PointPipeline two(options, LoadOptions{false});
    PointStats stats;
    FramePoints a = one.Frame(3), b = two.Frame(3, &stats);
    ASSERT_EQ(a.size(), 20000u);
    EXPECT_EQ(a.hologram.x, b.hologram.x);
    EXPECT_EQ(a.hologram.depth, b.hologram.depth);
    EXPECT_EQ(a.hologram.amplitude, b.hologram.amplitude);
    EXPECT_EQ(a.hologram.phase, b.hologram.phase);
    EXPECT_EQ(a.hologram.channel, b.hologram.channel);
    EXPECT_EQ(a.diskRadius, b.diskRadius);
    EXPECT_EQ(stats.rays, 20000u);
    EXPECT_GT(stats.shadowRays, 0u);
    // Every channel is used (green and red bunnies, white wall), depths within [d_min, d_max].
    int used[3] = {0, 0, 0};
    for (uint8_t c : a.hologram.channel) ++used[c];
    for (int c = 0; c < 3; ++c) EXPECT_GT(used[c], 1000) << c;
    for (double d : a.hologram.depth) {
        ASSERT_GE(d, options.hologram.dMin);
        ASSERT_LE(d, options.hologram.dMax);
    }
}

}  // namespace
}  // namespace holo

namespace holo {
namespace {

TEST(ProjectBench, ReportsTheKeysHoloBenchPrints) {
    Config config;
    RunOptions options = ParseRunOptions(config);
    options.slm.width = 192, options.slm.height = 108;  // small gbuffer / viewport views
    PointsBenchSpec spec;
    spec.points = 2000;
    spec.repetitions = 1;
    auto results = BenchmarkScenePoints(options, spec);
    ASSERT_EQ(results.size(), 6u);
    EXPECT_EQ(results[0].first, "scatter.raycast.points_per_second");
    EXPECT_EQ(results[2].first, "scatter.viewports:3.points_per_second");
    EXPECT_EQ(results[4].first, "shade.rays_per_second");
    for (const auto& [key, value] : results) EXPECT_GT(value, 0.0) << key;
}

}  // namespace
}  // namespace holo
