// hologram.wrp end to end: the layout's choice (the exact fewest-fragment depths, the cost
// model's K), the key's parsing and holo.toml round trip, and the frame renderer's SLM fields on
// every layout against the paper's plane. Figures measured when written are in the comments.
#include "holo/pipeline/recording_planes.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "holo/pipeline/render.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

RunOptions Options(const std::vector<std::string>& sets) {
    Config config;
    for (const std::string& s : sets) config.Set(s);
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

HologramPoints UniformDepths(std::size_t count, double dMax, uint32_t seed, double halfWidth = 4e-3,
                             double halfHeight = 2.4e-3) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    HologramPoints points;
    points.reserve(count);
    for (std::size_t n = 0; n < count; ++n)
        points.push_back((2 * unit(rng) - 1) * halfWidth, (2 * unit(rng) - 1) * halfHeight, dMax * unit(rng),
                         float(0.5 + unit(rng)), float(6.283185307179586 * unit(rng)), uint8_t(n % 3));
    return points;
}

TEST(RecordingPlaneChoice, FewestFragmentDepthsSitAtTheClusters) {
    // Three depth clusters (1.3, 4.4 and 7.0 mm, as on the demo scene) with some spread: three
    // planes land on their weighted means, within the histogram's bin (9 mm / 512 = 18 um).
    const RunOptions options = Options({});
    HologramPoints points;
    std::mt19937 rng(5);
    std::normal_distribution<double> spread(0.0, 0.1e-3);
    for (double centre : {1.3e-3, 4.4e-3, 7.0e-3})
        for (int n = 0; n < 2000; ++n) points.push_back(0, 0, centre + spread(rng), 1.0f, 0.0f, uint8_t(n % 3));
    const RecordingPlanes planes = FewestFragmentPlanes(options, points, 3);
    ASSERT_EQ(planes.Count(), 3);
    EXPECT_NEAR(planes.depths[0], 1.3e-3, 2e-5);
    EXPECT_NEAR(planes.depths[1], 4.4e-3, 2e-5);
    EXPECT_NEAR(planes.depths[2], 7.0e-3, 2e-5);
    // Each point goes to the plane of its own cluster; fragments fall from the paper's plane's
    // by about (mean d'^2) / (spread^2), here more than 100 times.
    EXPECT_EQ(planes.PlaneOf(1.35e-3), 0);
    EXPECT_EQ(planes.PlaneOf(4.2e-3), 1);
    EXPECT_EQ(planes.PlaneOf(8.9e-3), 2);
    EXPECT_GT(ExpectedFragments(options, points, PaperPlanes()), 100.0 * ExpectedFragments(options, points, planes));
}

TEST(RecordingPlaneChoice, UniformDepthsGiveQuarterFragmentsOnACentredPlane) {
    // DESIGN.md's figure: with d' uniform in [0, 9 mm] the mean of d'^2 falls from 27 to 6.75
    // mm^2 with one plane at the middle: four times fewer fragments; K planes about K^2 fewer.
    const RunOptions options = Options({});
    const HologramPoints points = UniformDepths(200000, 9e-3, 3);
    const double paper = ExpectedFragments(options, points, PaperPlanes());
    const RecordingPlanes one = FewestFragmentPlanes(options, points, 1);
    EXPECT_NEAR(one.depths[0], 4.5e-3, 0.05e-3);
    EXPECT_NEAR(paper / ExpectedFragments(options, points, one), 4.0, 0.1);
    const RecordingPlanes three = FewestFragmentPlanes(options, points, 3);
    EXPECT_NEAR(paper / ExpectedFragments(options, points, three), 36.0, 2.0);
}

TEST(RecordingPlaneChoice, CostModelPicksTheSlmForAFewPointsAndSeveralPlanesForMillions) {
    const RunOptions options = Options({});
    const FrameCosts costs = DefaultFrameCosts(options);
    const RecordingPlanes few = ChooseRecordingPlanes(options, UniformDepths(20, 9e-3, 1), costs);
    EXPECT_TRUE(few.onSlm) << DescribePlanes(few);
    EXPECT_EQ(few.Count(), 0);
    const RecordingPlanes many = ChooseRecordingPlanes(options, UniformDepths(4000000, 9e-3, 2), costs);
    EXPECT_GE(many.Count(), 2) << DescribePlanes(many);
    // The choice is the least modelled time over K = 0..16.
    const HologramPoints points = UniformDepths(4000000, 9e-3, 2);
    const double chosen = ModelledSeconds(options, points, many, costs);
    EXPECT_LE(chosen, ModelledSeconds(options, points, PaperPlanes(), costs));
    EXPECT_LE(chosen, ModelledSeconds(options, points, SlmPlane(options.hologram.wrpDistance), costs));
    for (int k = 1; k <= 6; ++k)
        EXPECT_LE(chosen, ModelledSeconds(options, points, FewestFragmentPlanes(options, points, k), costs) * (1 + 1e-12));
    // The paper's amplitude rule keeps the paper's plane under "auto".
    const RunOptions paperRule = Options({"hologram.amplitude=\"paper\""});
    EXPECT_EQ(ChooseRecordingPlanes(paperRule, points, costs), PaperPlanes());
}

// PlanesNeedPoints against ChooseRecordingPlanes itself: where it says the points are not
// needed, the layout chosen from no points is the one chosen from 20,000; where it says they
// are, some layout differs (K = 2's fewest-fragment depths, "auto" on the CPU backend).
TEST(RecordingPlaneChoice, PlanesNeedPointsOnlyWhereTheChoiceReadsThem) {
    const HologramPoints none;
    struct Case {
        std::vector<std::string> sets;
        bool needs;
    };
    const std::vector<Case> cases = {
        {{"hologram.wrp=\"paper\""}, false},
        {{"hologram.wrp=0"}, false},
        {{"hologram.wrp=2", "hologram.wrp_depths=[0.001, 0.003]"}, false},
        {{"hologram.wrp=2"}, true},
        {{"hologram.wrp=\"auto\"", "render.backend=\"vulkan\""}, false},
        {{"hologram.wrp=\"auto\"", "hologram.amplitude=\"paper\""}, false},
        {{"hologram.wrp=\"auto\"", "render.points=4000000"}, true},
    };
    for (const Case& c : cases) {
        const RunOptions options = Options(c.sets);
        const HologramPoints points = UniformDepths(20000, options.hologram.dMax, 5);
        EXPECT_EQ(PlanesNeedPoints(options), c.needs) << c.sets.front();
        const FrameCosts costs = DefaultFrameCosts(options);
        if (!c.needs) {
            EXPECT_TRUE(ChooseRecordingPlanes(options, none, costs) == ChooseRecordingPlanes(options, points, costs))
                << c.sets.front();
        }
    }
    // K = 2 from no points cannot be the points' fewest-fragment depths.
    const RunOptions two = Options({"hologram.wrp=2"});
    const HologramPoints points = UniformDepths(20000, two.hologram.dMax, 5);
    EXPECT_FALSE(ChooseRecordingPlanes(two, none, DefaultFrameCosts(two)) ==
                 ChooseRecordingPlanes(two, points, DefaultFrameCosts(two)));
}

TEST(RecordingPlaneKeys, ParseAndRoundTripThroughHoloToml) {
    EXPECT_EQ(Options({}).hologram.wrp, WrpMode::Auto);
    EXPECT_EQ(Options({"hologram.wrp=\"paper\""}).hologram.wrp, WrpMode::Paper);
    const RunOptions three = Options({"hologram.wrp=3"});
    EXPECT_EQ(three.hologram.wrp, WrpMode::Count);
    EXPECT_EQ(three.hologram.wrpCount, 3);
    EXPECT_EQ(Options({"hologram.wrp=0"}).hologram.wrpCount, 0);
    for (const char* bad : {"hologram.wrp=-1", "hologram.wrp=17", "hologram.wrp=\"far\"", "hologram.wrp=2.5"}) {
        try {
            Options({bad});
            ADD_FAILURE() << bad << " was accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("hologram.wrp"), std::string::npos) << e.what();
        }
    }
    for (std::vector<std::string> bad : {std::vector<std::string>{"hologram.wrp=2", "hologram.wrp_depths=[0.001]"},
                                         {"hologram.wrp=\"auto\"", "hologram.wrp_depths=[0.001]"},
                                         {"hologram.wrp=2", "hologram.wrp_depths=[0.004, 0.001]"},
                                         {"hologram.wrp=1", "hologram.wrp_depths=[0.02]"}})
        EXPECT_THROW(Options(bad), InputError) << bad[1];
    // What a run writes into holo.toml reads back as the same layout.
    RecordingPlanes planes;
    planes.depths = {1.25e-3, 4.5e-3, 7.125e-3};
    Config config = Config::FromString(ToToml(WithPlanes(Options({}), planes)));
    const RunOptions back = ParseRunOptions(config);
    EXPECT_EQ(ChooseRecordingPlanes(back, HologramPoints{}, FrameCosts{}), planes);
    Config slm = Config::FromString(ToToml(WithPlanes(Options({}), SlmPlane(0.01))));
    EXPECT_TRUE(ChooseRecordingPlanes(ParseRunOptions(slm), HologramPoints{}, FrameCosts{}).onSlm);
}

// The up-front memory estimate counts every plane a layout uses: K planes of three channels,
// each with its WRP and transfer function; "auto" one until its first frame chooses (the frame
// renderer checks the chosen layout then).
TEST(RecordingPlaneMemory, FrameEstimateGrowsWithThePlanes) {
    const RunOptions one = Options({"hologram.wrp=1"}), three = Options({"hologram.wrp=3"});
    EXPECT_EQ(MostRecordingPlanes(Options({"hologram.wrp=\"paper\""})), 1);
    EXPECT_EQ(MostRecordingPlanes(Options({"hologram.wrp=0"})), 1);
    EXPECT_EQ(MostRecordingPlanes(three), 3);
    const RunOptions automatic = Options({});
    EXPECT_EQ(MostRecordingPlanes(automatic), 1);  // until the first frame chooses
    const WrpLayout layout = ChooseWrpLayout(one);
    const double wrpBytes = double(layout.grid.width) * double(layout.grid.height) * 8.0;
    // Two more planes: at least their three channels' WRPs (and transfer functions beside).
    EXPECT_GE(double(EstimateFrameBytes(three)) - double(EstimateFrameBytes(one)), 2.0 * 3.0 * wrpBytes);
    EXPECT_EQ(EstimateFrameBytes(automatic), EstimateFrameBytes(one));
}

TEST(RecordingPlaneChoice, MeasuredCostsAreKeptBesideTheWisdomAndADamagedFileIsIgnored) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "holo_frame_costs_test";
    std::filesystem::remove_all(dir);
    RunOptions options = Options({});
    options.propagate.cacheDir = dir.string();
    EXPECT_FALSE(MachineUnitCosts(options).measured);
    UnitCosts unit;
    unit.fragment = 2e-10;
    unit.fft = 3e-10;
    ASSERT_TRUE(SaveUnitCosts(options, unit));
    const UnitCosts back = MachineUnitCosts(options);
    EXPECT_TRUE(back.measured);
    EXPECT_EQ(back.fragment, 2e-10);
    EXPECT_EQ(back.fft, 3e-10);
    EXPECT_GT(DefaultFrameCosts(options).plane, FrameCostsFrom(options, UnitCosts{}).plane);
    for (const char* damaged : {"{\"fragment_seconds\": -1}", "not json", ""}) {
        std::FILE* f = std::fopen((dir / "frame_costs.json").string().c_str(), "w");
        std::fputs(damaged, f);
        std::fclose(f);
        EXPECT_FALSE(MachineUnitCosts(options).measured) << damaged;
    }
    std::filesystem::remove_all(dir);
}

FrameResult RenderWith(const HologramPoints& points, std::vector<std::string> sets) {
    sets.insert(sets.end(), {"slm.width=160", "slm.height=96", "hologram.wrp_distance=0.002", "hologram.d_max=0.0018"});
    FrameRenderer renderer(Options(sets), FixedPoints(points));
    return renderer.Render(0, true);
}

TEST(RecordingPlaneRender, EveryLayoutCarriesThePaperPlanesEnergy) {
    // The frame renderer on 300 points, depths 0 to 1.8 mm, z_w = 2 mm, over the SLM and part of
    // its guard band, on K = 0 (straight onto the SLM), 1, 2 and 3 planes against the paper's
    // plane, all three channels: the recorded energy (the colour balance of channel_power.json;
    // for K = 0 the points' own, EstimateWrpEnergy) within 2% (measured within 1.7%), and the SLM field's energy within 5% for
    // every K (measured within 3.5%). The fields themselves differ by the disks' edge diffraction
    // (splat/recording_planes_test.cpp checks the focused points).
    const HologramPoints points = UniformDepths(300, 1.8e-3, 9, 0.45e-3, 0.3e-3);
    const FrameResult paper = RenderWith(points, {"hologram.wrp=\"paper\""});
    auto energy = [](const ComplexPlane& f) {
        double e = 0.0;
        for (const Complex& v : f.data) e += std::norm(v);
        return e;
    };
    for (int k = 0; k <= 3; ++k) {
        const FrameResult other = RenderWith(points, {fmt::format("hologram.wrp={}", k)});
        for (int c = 0; c < kChannels; ++c) {
            EXPECT_NEAR(other.energy[c] / paper.energy[c], 1.0, 0.02) << k << " planes, channel " << c;
            EXPECT_NEAR(energy(other.fields[c]) / energy(paper.fields[c]), 1.0, 0.05) << k << " planes, channel " << c;
            std::printf("%d planes, channel %d: recorded energy %.4f, SLM energy %.4f of the paper plane's\n", k, c,
                        other.energy[c] / paper.energy[c], energy(other.fields[c]) / energy(paper.fields[c]));
        }
        EXPECT_EQ(other.stats.counters.at("recording_planes"), k);
    }
}

TEST(RecordingPlaneRender, SameBytesForAnyThreadCount) {
    const HologramPoints points = UniformDepths(500, 1.8e-3, 4, 0.45e-3, 0.3e-3);
    FrameResult one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = RenderWith(points, {"hologram.wrp=3"});
    }
    two = RenderWith(points, {"hologram.wrp=3"});
    for (int c = 0; c < kChannels; ++c) EXPECT_EQ(one.levels[c], two.levels[c]);
}

}  // namespace
}  // namespace holo
