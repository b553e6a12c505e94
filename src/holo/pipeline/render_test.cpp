// The render stage end to end: splatting against the optics core's point field, superposition
// of batches, determinism across thread counts, and depth of field on the demo scene.
#include "holo/pipeline/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>
#include <memory>

#include "holo/encode/phase.h"
#include "holo/pipeline/sources.h"
#include "holo/project/pipeline.h"
#include "holo/reconstruct/reconstruct.h"
#include "holo/util/error.h"
#include "holo/splat/psf.h"
#include "holo/util/config.h"
#include "holo/util/parallel.h"

namespace holo {
namespace {

RunOptions SmallOptions(int width, int height, int64_t points) {
    Config config;
    config.Set(fmt::format("slm.width={}", width));
    config.Set(fmt::format("slm.height={}", height));
    config.Set(fmt::format("render.points={}", points));
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

double RelativeL2(const ComplexPlane& a, const ComplexPlane& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        num += std::norm(std::complex<double>(a.data[i]) - std::complex<double>(b.data[i]));
        den += std::norm(std::complex<double>(b.data[i]));
    }
    return std::sqrt(num / den);
}

// The splat stage with occlusion off (no masks, or masks with every segment visible) is the
// optics core's point field: identical bytes with and without all-visible masks (relative
// error 0, the issue asks for under 1e-5), and against the double-precision scalar
// reference on the demo scene's points, all three channels: tolerance 3e-5 relative L2,
// measured up to 1.4e-5 (float accumulation over disks of up to ~150 px radius).
TEST(RenderSplat, WithoutOcclusionEqualsThePointField) {
    RunOptions options = SmallOptions(240, 136, 3000);
    PointPipeline pipeline(options);
    FramePoints frame = pipeline.Frame(0);
    ASSERT_GT(frame.size(), 2000u);
    WrpLayout layout = ChooseWrpLayout(options);
    std::vector<uint16_t> allVisible(frame.size(), kAllSegments);
    for (int c = 0; c < kChannels; ++c) {
        ComplexPlane fast(layout.grid.width, layout.grid.height), masked = fast, reference = fast;
        SplatChannel(frame.hologram, c, options, layout, fast);
        SplatChannel(frame.hologram, c, options, layout, masked, allVisible.data());
        AddPointFieldReference(frame.hologram, c, FieldSettings(options, c), layout.grid, reference);
        double error = RelativeL2(fast, reference);
        EXPECT_LT(error, 3e-5) << "channel " << c;
        EXPECT_EQ(std::memcmp(fast.data.data(), masked.data.data(), fast.size() * sizeof(Complex)), 0);
    }
}

// Progressive refinement: two batches accumulated give the field of their union at once.
// Float sums in another order: tolerance 1e-5, measured about 1e-7.
TEST(RenderAccumulate, BatchesSuperpose) {
    RunOptions options = SmallOptions(192, 108, 2000);
    PointPipeline pipeline(options);
    auto batches = std::make_shared<std::array<HologramPoints, 2>>();
    (*batches)[0] = pipeline.Frame(0).hologram;
    (*batches)[1] = pipeline.Frame(1).hologram;
    auto both = std::make_shared<HologramPoints>((*batches)[0]);
    both->append((*batches)[1], 0, (*batches)[1].size());

    FrameRenderer progressive(options, [batches](int f, Stats&) { return SplatInput{&(*batches)[f], nullptr}; });
    progressive.Accumulate(0, false);
    FrameResult refined = progressive.Accumulate(1, true);
    EXPECT_EQ(progressive.AccumulatedFrames(), 2);
    FrameRenderer once(options, [both](int, Stats&) { return SplatInput{both.get(), nullptr}; });
    FrameResult all = once.Render(0, true);
    for (int c = 0; c < kChannels; ++c) EXPECT_LT(RelativeL2(refined.fields[c], all.fields[c]), 1e-5) << c;
    progressive.ResetAccumulation();
    EXPECT_EQ(progressive.AccumulatedFrames(), 0);
    FrameResult first = progressive.Accumulate(0, true);
    FrameRenderer single(options, [batches](int, Stats&) { return SplatInput{&(*batches)[0], nullptr}; });
    EXPECT_LT(RelativeL2(first.fields[1], single.Render(0, true).fields[1]), 1e-6);
}

// Frames first .. first + count - 1 of a RenderSequence against one Render after another on a
// second renderer: levels, fields, energy and counters byte for byte, handed over in order,
// each frame's total positive.
void ExpectSequenceEqualsRenders(const RunOptions& options, int first, int count) {
    FrameRenderer single(options, MakePointSource(options, ""));
    FrameRenderer pipelined(options, MakePointSource(options, ""));
    std::vector<int> order, expected;
    pipelined.RenderSequence(first, count, true, [&](int f, FrameResult& result) {
        order.push_back(f);
        FrameResult reference = single.Render(f, true);
        for (int c = 0; c < kChannels; ++c) {
            EXPECT_EQ(result.levels[c], reference.levels[c]) << "frame " << f << " channel " << c;
            EXPECT_EQ(result.fields[c].data, reference.fields[c].data) << "frame " << f << " channel " << c;
        }
        EXPECT_EQ(result.energy, reference.energy);
        for (const char* counter : {"points", "fragments", "recording_planes", "occlusion_rays"})
            EXPECT_EQ(result.stats.counters[counter], reference.stats.counters[counter]) << counter;
        EXPECT_GT(result.stats.milliseconds["total"], 0.0);
    });
    for (int f = first; f < first + count; ++f) expected.push_back(f);
    EXPECT_EQ(order, expected);
}

// DESIGN.md "Time multiplexing": the same seed gives the same bytes whatever the thread
// count (scatter, shading, occlusion, splat, propagation and encoding all included).
// The pipelined loop (the next frame's points made while the backend finishes the current
// one) hands over the same frames as one Render call after another.
TEST(RenderSequence, SameFramesAsRenderOneByOne) { ExpectSequenceEqualsRenders(SmallOptions(160, 90, 2000), 2, 3); }

// The next frame started before the current one is handed over (HOLO_NEXT_FRAME_FIRST=1, the
// order a GPU backend uses, asked here of the CPU backend): the same frames as one Render after
// another, byte for byte, in order (the frame started early does not touch the one being
// handed over); an unknown value is an input error.
TEST(RenderSequence, NextFrameStartedFirstHandsOverTheSameFrames) {
    const RunOptions options = SmallOptions(160, 90, 2000);
    setenv("HOLO_NEXT_FRAME_FIRST", "1", 1);
    ExpectSequenceEqualsRenders(options, 1, 3);
    setenv("HOLO_NEXT_FRAME_FIRST", "yes", 1);
    FrameRenderer renderer(options, MakePointSource(options, ""));
    EXPECT_THROW(renderer.RenderSequence(0, 1, false, [](int, FrameResult&) {}), InputError);
    unsetenv("HOLO_NEXT_FRAME_FIRST");
}

// --stats' set-up counters: a frame on the paper's plane uses one transfer function per
// channel (built, loaded from the disk cache or reused) and FFT plans of its grid.
TEST(RenderStats, PropagatorSetupIsCounted) {
    RunOptions options = SmallOptions(96, 64, 200);
    options.hologram.wrp = WrpMode::Paper;
    FrameRenderer renderer(options, MakePointSource(options, ""));
    renderer.Render(0, false);
    Stats stats;
    CountPropagatorSetup(stats);
    EXPECT_GE(stats.counters["transfers_built"] + stats.counters["transfers_loaded"] +
                  stats.counters["transfers_reused"],
              3);
    EXPECT_GE(stats.counters["fft_plans_estimated"] + stats.counters["fft_plans_measured"] +
                  stats.counters["fft_plans_from_wisdom"],
              1);
}

TEST(RenderDeterminism, SameBytesWithOneAndTwoThreads) {
    RunOptions options = SmallOptions(240, 136, 5000);
    std::array<std::vector<uint8_t>, kChannels> levels[2];
    for (int t = 0; t < 2; ++t) {
        ThreadLimit limit(t + 1);
        SharedPropagator().Configure(AsmSettings{"", t + 1});
        FrameRenderer renderer(options, MakePointSource(options, ""));
        levels[t] = renderer.Render(1, false).levels;
    }
    SharedPropagator().Configure(AsmSettings{});
    for (int c = 0; c < kChannels; ++c) EXPECT_EQ(levels[0][c], levels[1][c]) << "channel " << c;
    // Keeping the fields (the SLM windows cut out) changes no level: the phase coder reads the
    // window in place otherwise.
    FrameRenderer renderer(options, MakePointSource(options, ""));
    FrameResult kept = renderer.Render(1, true);
    for (int c = 0; c < kChannels; ++c) {
        EXPECT_EQ(kept.levels[c], levels[0][c]) << "channel " << c;
        EXPECT_EQ(kept.levels[c], EncodePhase(kept.fields[c], Lut::Linear())) << "channel " << c;
    }
}

// Local contrast (std / mean over 5 x 5 windows, averaged over a mask) of an intensity image:
// a diffuse surface in focus is fully developed speckle (contrast near 1); out of focus the
// blur of many points averages it down.
double LocalContrast(const RealPlane& image, const std::vector<uint8_t>& mask) {
    double sum = 0;
    int count = 0;
    for (int j = 2; j + 2 < image.height; ++j)
        for (int i = 2; i + 2 < image.width; ++i) {
            if (!mask[std::size_t(j) * image.width + i]) continue;
            double m = 0, m2 = 0;
            for (int dj = -2; dj <= 2; ++dj)
                for (int di = -2; di <= 2; ++di) {
                    double v = image(i + di, j + dj);
                    m += v, m2 += v * v;
                }
            m /= 25, m2 /= 25;
            if (m <= 0) continue;
            sum += std::sqrt(std::max(0.0, m2 - m * m)) / m;
            ++count;
        }
    return count ? sum / count : 0.0;
}

// On the demo scene, the reconstruction focused on the front (green) bunny is sharper there
// than the one focused on the wall, and the reverse on the wall. Measured (480 x 270, 20000
// points, 3 frames, seed 1; deterministic): front region 0.566 focused there vs 0.537 focused
// on the wall; wall region 1.197 focused there vs 0.548 focused on the front. The front
// margin is small: the defocused wall's light that leaks past the 16-segment occlusion
// covers the small front bunny with a smooth haze.
TEST(RenderDemo, FocusOnTheFrontObjectIsSharperThereAndTheWallBehindTheReverse) {
    RunOptions options = SmallOptions(480, 270, 20000);
    options.render.frames = 3;
    PointPipeline pipeline(options);
    FramePoints frame = pipeline.Frame(0);
    const SlmSpec& slm = options.slm;
    // Masks from the points themselves: pixels of green-albedo points (the front bunny) and of
    // white points at the far end of the depth range (the wall).
    std::vector<uint8_t> front(std::size_t(slm.width) * slm.height, 0), wall = front;
    double frontZ = 0, wallZ = 0;
    int frontN = 0, wallN = 0;
    for (std::size_t i = 0; i < frame.size(); ++i) {
        int col = int(std::lround(slm.ColumnOf(frame.hologram.x[i]))), row = int(std::lround(slm.RowOf(frame.hologram.y[i])));
        if (col < 0 || row < 0 || col >= slm.width || row >= slm.height) continue;
        float r = frame.scene.albedo[0][i], g = frame.scene.albedo[1][i], b = frame.scene.albedo[2][i];
        double z = options.hologram.wrpDistance - frame.hologram.depth[i];
        std::size_t pixel = std::size_t(row) * slm.width + col;
        if (g > 2 * r && g > 2 * b) front[pixel] = 1, frontZ += z, ++frontN;
        else if (std::abs(r - g) < 0.05f && std::abs(g - b) < 0.05f && frame.hologram.depth[i] > 0.6 * options.hologram.dMax)
            wall[pixel] = 1, wallZ += z, ++wallN;
    }
    // Dilate the sparse point masks into regions (a pixel within 3 px of a point), then keep
    // the front region's interior, away from the silhouette where the wall's blur leaks in.
    auto dilate = [&](const std::vector<uint8_t>& in, int radius) {
        std::vector<uint8_t> out(in.size(), 0);
        for (int j = 0; j < slm.height; ++j)
            for (int i = 0; i < slm.width; ++i) {
                if (!in[std::size_t(j) * slm.width + i]) continue;
                for (int dj = -radius; dj <= radius; ++dj)
                    for (int di = -radius; di <= radius; ++di) {
                        int x = i + di, y = j + dj;
                        if (x >= 0 && y >= 0 && x < slm.width && y < slm.height) out[std::size_t(y) * slm.width + x] = 1;
                    }
            }
        return out;
    };
    auto erode = [&](const std::vector<uint8_t>& in, int radius) {
        std::vector<uint8_t> inverse(in.size());
        for (std::size_t p = 0; p < in.size(); ++p) inverse[p] = !in[p];
        std::vector<uint8_t> grown = dilate(inverse, radius), out(in.size());
        for (std::size_t p = 0; p < in.size(); ++p) out[p] = !grown[p];
        return out;
    };
    front = erode(dilate(front, 3), 12);
    wall = erode(dilate(wall, 3), 12);
    ASSERT_GT(frontN, 200);
    ASSERT_GT(wallN, 2000);
    frontZ /= frontN, wallZ /= wallN;

    FrameRenderer renderer(options, MakePointSource(options, ""));
    ChannelFrames frames;
    for (int f = 0; f < options.render.frames; ++f) {
        FrameResult result = renderer.Render(f, false);
        for (int c = 0; c < kChannels; ++c) {
            RealPlane phase(slm.width, slm.height);
            for (std::size_t p = 0; p < phase.size(); ++p) phase.data[p] = float(kTwoPi * result.levels[c][p] / 256.0);
            frames[c].push_back(std::move(phase));
        }
    }
    ReconstructOptions reconstruct;
    reconstruct.focus = {frontZ, wallZ};
    std::vector<RgbPlanes> images = ReconstructFocalStack(frames, slm, reconstruct);
    // Green channel: the front bunny is green, the wall white.
    const RealPlane& atFront = images[0].channel[1];
    const RealPlane& atWall = images[1].channel[1];
    double frontSharpAtFront = LocalContrast(atFront, front), frontSharpAtWall = LocalContrast(atWall, front);
    double wallSharpAtFront = LocalContrast(atFront, wall), wallSharpAtWall = LocalContrast(atWall, wall);
    std::printf("front z %.3f mm: contrast %.3f (focused there) vs %.3f (focused on the wall)\n", frontZ * 1e3,
                frontSharpAtFront, frontSharpAtWall);
    std::printf("wall  z %.3f mm: contrast %.3f (focused there) vs %.3f (focused on the front)\n", wallZ * 1e3,
                wallSharpAtWall, wallSharpAtFront);
    EXPECT_GT(frontSharpAtFront, frontSharpAtWall);
    EXPECT_GT(wallSharpAtWall, wallSharpAtFront);
}

}  // namespace
}  // namespace holo
