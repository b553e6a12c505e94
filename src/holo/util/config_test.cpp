#include "holo/util/config.h"

#include <gtest/gtest.h>

#include "holo/core/options.h"
#include "holo/util/error.h"

namespace holo {
namespace {

TEST(Config, DefaultsMatchDesign) {
    Config config;
    RunOptions o = ParseRunOptions(config);
    config.CheckAllRead();
    EXPECT_EQ(o.slm.width, 1920);
    EXPECT_EQ(o.slm.height, 1080);
    EXPECT_DOUBLE_EQ(o.slm.pitch, 4.5e-6);
    EXPECT_DOUBLE_EQ(o.hologram.wrpDistance, 0.01);
    EXPECT_DOUBLE_EQ(o.hologram.dMax, 0.009);
    EXPECT_EQ(o.render.points, 100000);
    EXPECT_EQ(o.render.scatter, "raycast");
}

// propagate.padding: "linear" by default (docs/propagation.md "Accuracy"), every value read back
// from ToToml, anything else refused naming the key.
TEST(Config, PropagatePadding) {
    Config defaults;
    EXPECT_EQ(ParseRunOptions(defaults).propagate.padding, Padding::Linear);
    for (const char* name : {"linear", "guard", "2x"}) {
        Config config;
        config.Set(std::string("propagate.padding=") + name);
        RunOptions o = ParseRunOptions(config);
        EXPECT_STREQ(PaddingName(o.propagate.padding), name);
        Config again = Config::FromString(ToToml(o), "again.toml");
        EXPECT_EQ(ParseRunOptions(again).propagate.padding, o.propagate.padding) << name;
    }
    Config bad;
    bad.Set("propagate.padding=4x");
    try {
        ParseRunOptions(bad);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("propagate.padding"), std::string::npos) << e.what();
    }
}

TEST(Config, SetOverridesAndTypos) {
    Config config = Config::FromString("[slm]\nwidth = 64\n[hologram]\nradius_scale = 0.5\n", "a.toml");
    config.Set("slm.height=32");
    config.Set("render.points=1e4");
    config.Set("hologram.trig=fast");
    RunOptions o = ParseRunOptions(config);
    EXPECT_EQ(o.slm.width, 64);
    EXPECT_EQ(o.slm.height, 32);
    EXPECT_EQ(o.render.points, 10000);
    EXPECT_EQ(o.hologram.trig, TrigMode::Fast);
    EXPECT_DOUBLE_EQ(o.hologram.radiusScale, 0.5);
    config.CheckAllRead();

    Config typo = Config::FromString("[hologram]\nwrp_distanse = 0.02\n", "b.toml");
    ParseRunOptions(typo);
    try {
        typo.CheckAllRead();
        FAIL() << "unknown key accepted";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "b.toml: unknown key 'hologram.wrp_distanse'");
    }
}

TEST(Config, WrongTypeAndImpossibleValuesNameTheKey) {
    Config wrongType = Config::FromString("[slm]\npitch = \"small\"\n", "c.toml");
    try {
        ParseRunOptions(wrongType);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("slm.pitch"), std::string::npos) << e.what();
    }
    Config tooLong = Config::FromString("", "d.toml");
    tooLong.Set("slm.wavelengths=[638e-9, 10e-6, 450e-9]");
    try {
        ParseRunOptions(tooLong);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("slm.wavelengths[1]"), std::string::npos) << e.what();
    }
    EXPECT_THROW(Config::FromString("[slm\n", "e.toml"), InputError);
    EXPECT_THROW(Config::FromFile("/nonexistent/holo.toml"), InputError);
}

TEST(Slm, GratingEquationAndGuardBand) {
    SlmSpec slm = SlmPreset("holoeye-luna");
    EXPECT_NEAR(slm.SinThetaMax(1), 520e-9 / 9e-6, 1e-15);
    // Green: tan(asin(0.05778)) = 0.057874; guard = 0.01 * tan / 4.5e-6.
    EXPECT_NEAR(slm.TanThetaMax(1), 0.0578741, 1e-6);
    EXPECT_EQ(GuardBandPixels(slm, 0.01), 158);  // red: 0.01 * 0.071060 / 4.5e-6 = 157.9
    EXPECT_THROW(SlmPreset("nope"), InputError);
}

}  // namespace
}  // namespace holo

namespace holo {
namespace {

TEST(Config, TomlRoundTrip) {
    Config config = Config::FromString(R"(
[slm]
width = 640
height = 360
[hologram]
radius_scale = 0.25
trig = "fast"
[render]
points = 12345
frames = 3
scatter = "viewports:3"
[scene]
camera_position = [0, 1, 5]
camera_target = [0, 0, 0]
[[scene.lights]]
type = "directional"
direction = [0, -1, -1]
color = [1, 0.5, 0.25]
intensity = 2.5
)", "r.toml");
    RunOptions a = ParseRunOptions(config);
    config.CheckAllRead();
    Config again = Config::FromString(ToToml(a), "again.toml");
    RunOptions b = ParseRunOptions(again);
    again.CheckAllRead();
    EXPECT_EQ(ToToml(a), ToToml(b));
    EXPECT_EQ(b.slm.width, 640);
    EXPECT_EQ(b.render.scatter, "viewports:3");
    ASSERT_EQ(b.scene.lights.size(), 1u);
    EXPECT_EQ(b.scene.lights[0].type, LightOptions::Type::Directional);
    EXPECT_DOUBLE_EQ(b.scene.lights[0].intensity, 2.5);
    EXPECT_TRUE(b.scene.hasCamera);
}

}  // namespace
}  // namespace holo
