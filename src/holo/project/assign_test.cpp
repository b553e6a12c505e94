// render.channel_select = "even" (the paper's Figure 5 baseline): exact thirds per frame, and
// the same expected intensity per channel as the importance-sampled choice of Eq. 2-3.
#include <gtest/gtest.h>

#include <cmath>

#include "holo/project/assign_math.h"
#include "holo/project/project.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

// Points of colour c = (0.4, 1.0, 0.6): the even split gives each channel n/3 points (exactly,
// n divisible by 3) in every frame, and sum over points of a^2 [k = channel] / n = c_k exactly
// up to float rounding (measured relative error 3e-7), where importance sampling gives c_k in
// expectation only. Black points and channels get amplitude 0.
TEST(AssignChannel, EvenSplitGivesThirdsAndTheSameExpectedIntensity) {
    Config config;
    config.Set("render.channel_select=\"even\"");
    RunOptions options = ParseRunOptions(config);
    ASSERT_EQ(options.render.channelSelect, ChannelSelect::Even);
    constexpr int kPoints = 30000;
    const float colour[3] = {0.4f, 1.0f, 0.6f};
    for (int f : {0, 1, 5}) {
        FramePoints frame;
        frame.frame = f;
        frame.camera = LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0, 16.0 / 9.0, 0.07);
        frame.scene.resize(kPoints);
        for (int i = 0; i < kPoints; ++i) {
            frame.scene.position[2][i] = -3.0f;
            for (int c = 0; c < 3; ++c) frame.scene.radiance[c][i] = colour[c];
        }
        frame.scene.shaded = true;
        AssignAndProject(frame, options);
        double counts[3] = {0, 0, 0}, intensity[3] = {0, 0, 0};
        for (int i = 0; i < kPoints; ++i) {
            int k = frame.hologram.channel[i];
            EXPECT_EQ(k, (i + f) % 3);
            counts[k] += 1;
            intensity[k] += double(frame.hologram.amplitude[i]) * frame.hologram.amplitude[i];
        }
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(counts[k], kPoints / 3);
            EXPECT_NEAR(intensity[k] / kPoints, colour[k], 1e-5 * colour[k]) << k;
        }
    }
    EXPECT_EQ(EvenAmplitude(0.0f, 1.0f), 0.0f);
    EXPECT_FLOAT_EQ(EvenAmplitude(1.0f / 3.0f, 1.0f), 1.0f);
}

TEST(AssignChannel, ChannelSelectRejectsUnknownValues) {
    Config config;
    config.Set("render.channel_select=\"random\"");
    EXPECT_THROW(ParseRunOptions(config), InputError);
}

}  // namespace
}  // namespace holo
