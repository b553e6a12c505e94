// The evaluation (holo eval) at a small size: the trends the paper reports hold in simulation,
// perfect scores for identical images, the reference images and the output files.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "holo/eval/evaluation.h"
#include "holo/eval/reference.h"
#include "holo/io/test_support.h"
#include "holo/project/pipeline.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

namespace fs = std::filesystem;

RunOptions DemoOptions() {
    Config config;
    return ParseRunOptions(config);
}

// 256 x 144 (slm_scale 2/15 of the Luna), the WRP distance and depth range scaled alike, the
// points by the area: the quick evaluation's miniature, smaller still.
EvalOptions SmallEval() {
    Config config;
    config.Set("eval.slm_scale=0.13333333333333333");
    EvalOptions e = ParseEvalOptions(config, false);
    e.points = {10000, 100000};
    e.frames = {1, 4, 12};
    e.convergedPoints = 100000, e.convergedFrames = 12;
    e.channelPoints = 100000, e.channelFrames = 6;
    e.offAxisPoints = 1000000, e.offAxisFrames = 4;
    e.radiusScales = {1.0, 0.25};
    e.radiusPoints = 100000, e.radiusFrames = 2;
    e.viewports = {2};
    e.viewportPoints = 100000, e.viewportFrames = 2;
    e.depthRadiusScales = {0.25};
    e.depthPoints = 100000, e.depthFrames = 2;
    e.plots = false;
    return e;
}

TEST(EvalMetrics, IdenticalImagesArePerfect) {
    RunOptions options = MiniatureOptions(DemoOptions(), SmallEval());
    PointPipeline pipeline(options);
    PinholeReference reference = RenderPinholeReference(pipeline, options);
    ImageScore s = ScoreImage(reference.front.radiance, reference.front.radiance, 67.02);
    EXPECT_EQ(s.psnrLinear, std::numeric_limits<double>::infinity());
    EXPECT_EQ(s.psnrSrgb, std::numeric_limits<double>::infinity());
    EXPECT_DOUBLE_EQ(s.ssimLinear, 1.0);
    EXPECT_DOUBLE_EQ(s.ssimSrgb, 1.0);
    EXPECT_EQ(s.flip, 0.0);
    EXPECT_DOUBLE_EQ(s.scale, 1.0);
    // A scaled copy is perfect too: the least-squares scale undoes it.
    RgbPlanes half = reference.front.radiance;
    for (RealPlane& p : half.channel)
        for (float& v : p.data) v *= 0.5f;
    ImageScore h = ScoreImage(half, reference.front.radiance, 67.02);
    EXPECT_NEAR(h.scale, 2.0, 1e-6);
    EXPECT_GT(h.psnrSrgb, 60.0);
    EXPECT_NEAR(h.ssimSrgb, 1.0, 1e-6);
    EXPECT_LT(h.flip, 1e-3);
}

// The demo scene's pinhole reference: the wall fills the image (every pixel hits), the
// bunnies have the wall behind them; seen through a centred pupil nothing is off-axis-only,
// through a pupil at the edge a strip beside the bunnies is (wall hidden from the centre).
TEST(EvalReference, PinholeLayersAndOffAxisRegion) {
    RunOptions options = MiniatureOptions(DemoOptions(), SmallEval());
    PointPipeline pipeline(options);
    PinholeReference reference = RenderPinholeReference(pipeline, options);
    std::size_t front = 0, back = 0;
    for (std::size_t p = 0; p < reference.front.hit.size(); ++p)
        front += reference.front.hit[p], back += reference.back.hit[p];
    EXPECT_EQ(front, reference.front.hit.size());
    EXPECT_GT(back, front / 20);  // the bunnies' pixels: measured 3941 of 36864
    double focus = MedianRemappedDepth(reference, options);
    OffAxisView centre = OffAxisReference(reference, options, 0.0, focus);
    std::size_t centreOnly = 0, edgeOnly = 0;
    for (uint8_t m : centre.offAxisOnly) centreOnly += m;
    EXPECT_EQ(centreOnly, 0u);
    for (int c = 0; c < 3; ++c)
        EXPECT_EQ(centre.image.channel[c].data, reference.front.radiance.channel[c].data);
    OffAxisView edge = OffAxisReference(reference, options, 0.75, focus);
    for (uint8_t m : edge.offAxisOnly) edgeOnly += m;
    EXPECT_GT(edgeOnly, 50u);  // measured 316
    RecordProperty("off_axis_only_pixels", std::to_string(edgeOnly));
}

// The quick evaluation, smaller: 256 x 144, n_p (paper-equivalent) 1e4 and 1e5, n_h up to 12.
// Measured (release, 2 cores, occlusion on, 2026-12-15): SSIM sRGB at n_p 1e4 0.034 -> 0.060
// -> 0.112 for n_h 1, 4, 12 (0.029 -> 0.069 -> 0.148 at 1e5); importance against even: SSIM
// 0.092 against 0.088, FLIP and the coloured pixels' PSNR better too (docs/results.md has the
// quick run's values). About 5 s in a release build.
TEST(EvalTrends, QuickEvaluationShowsThePaperTrends) {
    holo::testing::ScopedTempDir dir;
    EvalOptions e = SmallEval();
    // The paper's trends on the paper's layout (one far recording plane). With hologram.wrp =
    // "auto" at this miniature (measured 2026-12-16) both arms of Figure 5 score better than on
    // the paper's plane, the even split more so: SSIM 0.130 vs 0.142, FLIP 0.858 vs 0.842,
    // coloured PSNR 8.80 vs 10.80 dB (importance vs even).
    RunOptions paperLayout = DemoOptions();
    paperLayout.hologram.wrp = WrpMode::Paper;
    EvalResults results = RunEvaluation(paperLayout, e, dir.Path().string(), [](const std::string&) {});

    const ResultTable* t1 = results.Find("table1");
    ASSERT_NE(t1, nullptr);
    for (int64_t np : e.points) {
        double previous = -1.0;
        for (int nh : e.frames)
            for (std::size_t r = 0; r < t1->Rows(); ++r)
                if (t1->Number(r, "n_p") == double(np) && t1->Number(r, "n_h") == nh) {
                    double ssim = t1->Number(r, "ssim_srgb");
                    EXPECT_GT(ssim, previous) << "SSIM must grow with n_h: n_p " << np << ", n_h " << nh;
                    RecordProperty(fmt::format("ssim_np{}_nh{}", np, nh), std::to_string(ssim));
                    previous = ssim;
                }
    }

    const ResultTable* f5 = results.Find("fig5");
    ASSERT_NE(f5, nullptr);
    ASSERT_EQ(f5->Text(0, "channel_select"), "importance");
    EXPECT_GT(f5->Number(0, "ssim_srgb"), f5->Number(1, "ssim_srgb"));
    EXPECT_LT(f5->Number(0, "flip"), f5->Number(1, "flip"));
    EXPECT_GT(f5->Number(0, "colour_psnr_srgb"), f5->Number(1, "colour_psnr_srgb"));
    RecordProperty("fig5_ssim",
                   fmt::format("{} vs {}", f5->Number(0, "ssim_srgb"), f5->Number(1, "ssim_srgb")));

    // Every table that scores against the pinhole scores against the defocus-aware reference too
    // (the same keys with "_defocus"), with finite values.
    for (const char* name : {"table1", "convergence", "table3", "table4", "fig5", "fig7"}) {
        const ResultTable* t = results.Find(name);
        ASSERT_NE(t, nullptr) << name;
        for (std::size_t r = 0; r < t->Rows(); ++r)
            for (const char* key : {"psnr_srgb", "ssim_srgb", "flip"}) {
                EXPECT_TRUE(std::isfinite(t->Number(r, key))) << name << " " << key;
                EXPECT_TRUE(std::isfinite(t->Number(r, std::string(key) + "_defocus"))) << name << " " << key;
            }
    }

    // A reconstruction defocuses what is off its focus plane, as it should: it matches the
    // defocus-aware reference better than the all-in-focus pinhole. Measured at n_p 1e5, n_h 12:
    // PSNR sRGB 11.93 dB against the pinhole, 12.22 against the defocus-aware reference; SSIM
    // 0.148 and 0.156 (the blur is at most 3.2 pixels here, under the speckle grain of 4). Figure
    // 7, whose blur reaches 9.5 pixels: SSIM 0.065 -> 0.069 (front), 0.053 -> 0.064 (back).
    std::size_t last = 0;
    for (std::size_t r = 0; r < t1->Rows(); ++r)
        if (t1->Number(r, "n_h") == e.frames.back() && t1->Number(r, "n_p") == double(e.points.back()))
            last = r;
    RecordProperty("table1_last_psnr", fmt::format("{:.3f} -> {:.3f}", t1->Number(last, "psnr_srgb"),
                                                   t1->Number(last, "psnr_srgb_defocus")));
    RecordProperty("table1_last_ssim", fmt::format("{:.4f} -> {:.4f}", t1->Number(last, "ssim_srgb"),
                                                   t1->Number(last, "ssim_srgb_defocus")));
    EXPECT_GT(t1->Number(last, "psnr_srgb_defocus"), t1->Number(last, "psnr_srgb"));
    // SSIM is not asked to follow: with energy-correct points (hologram.amplitude = "energy")
    // the speckle of the defocused front object spreads over the wall in focus, and SSIM's
    // structure term then scores the blurred reference and the pinhole alike (measured 0.1539
    // against the pinhole, 0.1527 against the defocus-aware reference; Figure 7 back 0.055 and
    // 0.052). PSNR, an energy measure, follows in both.
    const ResultTable* f7 = results.Find("fig7");
    ASSERT_NE(f7, nullptr);
    for (std::size_t r = 0; r < f7->Rows(); ++r)
        EXPECT_GT(f7->Number(r, "psnr_srgb_defocus"), f7->Number(r, "psnr_srgb")) << f7->Text(r, "focus");

    // Every experiment wrote its table; the outputs are complete.
    for (const char* name : {"table1", "convergence", "table3", "table4", "fig5", "fig6", "fig7"})
        EXPECT_NE(results.Find(name), nullptr) << name;
    WriteEvalOutputs(results, dir.Path().string(), "holo eval (test)", false);
    for (const char* file : {"eval.json", "report.md", "tables/table1.md", "tables/table1.csv",
                             "tables/table1.json", "images/reference.png", "images/reference_defocus.png",
                             "images/converged.png", "images/fig5_even.png"})
        EXPECT_TRUE(fs::exists(dir.Path() / file)) << file;
}

// Figure 6's trend: raycast beats gbuffer where only an off-axis eye sees, on the bar scene
// (eval.fig6_scene = "bar", docs/evaluation.md: a dark bar 1 m from the camera in front of a
// lit white wall at 4 m; pupils of radius 0.25 at x = -/+0.75 of the band, focused on the
// wall). The region, the wall that the bar uncovers through each pupil, is a strip 10 pixels
// wide and 144 tall beside the bar (1440 pixels per side). gbuffer has no points there, so only
// the light that the pupil's blur spreads in from the wall beside it (and the phase-only
// noise floor) lights it; raycast has points there.
// Measured at 256 x 144 (n_p 1e6 paper-equivalent, 17778 used, n_h 4; release, 2 cores,
// 1 to 2 s), seeds 1 to 5, per pupil: region brightness gbuffer 0.205 to 0.255, raycast
// 0.472 to 0.545 (a ratio of 1.9 to 2.5); region PSNR sRGB 5.33 to 6.00 dB against 8.62 to
// 8.94 (+2.6 to +3.6 dB); region FLIP 0.954 to 0.966 against 0.854 to 0.897. raycast stays
// well below 1: it samples a wall point in proportion to the part of the aperture that sees
// it, which falls from 1/2 at the bar's silhouette to almost 0 at the region's far side, and
// its points have the weight of fully visible ones. Tolerances: brightness ratio > 1.6, raycast
// closer to 1 by more than 0.15 (measured 0.24 to 0.31), PSNR +1.5 dB, FLIP -0.04.
// Parallax: the luminance correlation of every reconstruction with the view predicted by
// geometric optics is 0.36 to 0.41, with the mirrored one -0.06 to 0.04; required: 0.2 more.
// Checked to fail: with gbuffer in place of raycast (another seed) all eight region checks
// fail; with the parallax sign flipped every check fails.
TEST(EvalTrends, RaycastBeatsGbufferWhereOnlyAnOffAxisEyeSees) {
    holo::testing::ScopedTempDir dir;
    EvalOptions e = SmallEval();
    e.experiments = {"fig6"};
    e.fig6Scene = "bar";
    EvalResults results = RunEvaluation(DemoOptions(), e, dir.Path().string(), [](const std::string&) {});
    EXPECT_TRUE(fs::exists(dir.Path() / "scenes" / "fig6_bar.obj"));
    const ResultTable* f6 = results.Find("fig6");
    ASSERT_NE(f6, nullptr);
    double pixels[2][2] = {}, brightness[2][2] = {}, psnr[2][2] = {}, flip[2][2] = {};  // [method][side]
    int seen = 0;
    for (std::size_t r = 0; r < f6->Rows(); ++r) {
        const std::string method = f6->Text(r, "method"), side = f6->Text(r, "side");
        if (side == "mean") continue;
        const int m = method == "raycast" ? 1 : 0, k = side == "right" ? 1 : 0;
        pixels[m][k] = f6->Number(r, "region_pixels");
        brightness[m][k] = f6->Number(r, "region_brightness");
        psnr[m][k] = f6->Number(r, "region_psnr_srgb");
        flip[m][k] = f6->Number(r, "region_flip");
        const double corr = f6->Number(r, "corr_geometric"), mirrored = f6->Number(r, "corr_mirrored");
        EXPECT_GT(corr, mirrored + 0.2)
            << method << ", " << side << " pupil: the parallax must follow geometric optics";
        RecordProperty(fmt::format("{}_{}", method, side),
                       fmt::format("px {} brightness {:.3f} psnr {:.2f} flip {:.3f} corr {:.3f}/{:.3f}",
                                   pixels[m][k], brightness[m][k], psnr[m][k], flip[m][k], corr, mirrored));
        ++seen;
    }
    ASSERT_EQ(seen, 4);
    for (int k = 0; k < 2; ++k) {
        const char* side = k ? "right" : "left";
        EXPECT_GT(pixels[1][k], 1000) << side;  // measured 1440
        EXPECT_GT(brightness[1][k], 1.6 * brightness[0][k]) << side;
        EXPECT_LT(std::abs(1.0 - brightness[1][k]), std::abs(1.0 - brightness[0][k]) - 0.15) << side;
        EXPECT_GT(psnr[1][k], psnr[0][k] + 1.5) << side;
        EXPECT_LT(flip[1][k], flip[0][k] - 0.04) << side;
    }
}

// render.visibility_weight on Figure 6's bar scene: raycast's points on the partly uncovered
// wall get amplitude x sqrt(16 / visible segments), which undoes their sampling density (the
// part of the aperture that sees them), so the region comes closer to the reference's
// brightness; gbuffer is left as it is (its pinhole sampling does not depend on the aperture).
// Measured at the test's miniature (seed 1), region brightness of raycast per pupil:
// 0.525 -> 0.968 (left), 0.545 -> 0.931 (right). Required: closer to 1 by at least 0.1 on
// both sides, gbuffer unchanged.
TEST(EvalTrends, VisibilityWeightBringsTheUncoveredWallCloserToItsBrightness) {
    double brightness[2][2][2] = {};  // [weighted][method][side]
    for (int weighted = 0; weighted < 2; ++weighted) {
        holo::testing::ScopedTempDir dir;
        EvalOptions e = SmallEval();
        e.experiments = {"fig6"};
        e.fig6Scene = "bar";
        RunOptions options = DemoOptions();
        options.render.visibilityWeight = weighted == 1;
        EvalResults results = RunEvaluation(options, e, dir.Path().string(), [](const std::string&) {});
        const ResultTable* f6 = results.Find("fig6");
        ASSERT_NE(f6, nullptr);
        for (std::size_t r = 0; r < f6->Rows(); ++r) {
            const std::string method = f6->Text(r, "method"), side = f6->Text(r, "side");
            if (side == "mean") continue;
            brightness[weighted][method == "raycast" ? 1 : 0][side == "right" ? 1 : 0] =
                f6->Number(r, "region_brightness");
        }
    }
    for (int k = 0; k < 2; ++k) {
        RecordProperty(fmt::format("raycast_{}", k ? "right" : "left"),
                       fmt::format("{:.3f} -> {:.3f}", brightness[0][1][k], brightness[1][1][k]));
        EXPECT_LT(std::abs(1.0 - brightness[1][1][k]), std::abs(1.0 - brightness[0][1][k]) - 0.1) << k;
        EXPECT_DOUBLE_EQ(brightness[1][0][k], brightness[0][0][k]) << "gbuffer must not change";
    }
}

TEST(EvalTable, MarkdownCsvAndJson) {
    ResultTable t("t", "A table", {{"name", "name", -1}, {"value", "value", 2}});
    t.AddRow({std::string("a,b"), 1.23456});
    t.AddRow({std::string("c"), TableCell()});
    EXPECT_EQ(t.Markdown(), "| name | value |\n|---|---|\n| a,b | 1.23 |\n| c |  |\n");
    EXPECT_EQ(t.Csv(), "name,value\n\"a,b\",1.23456\nc,\n");
    EXPECT_DOUBLE_EQ(t.Number(0, "value"), 1.23456);
    EXPECT_TRUE(std::isnan(t.Number(1, "value")));
    EXPECT_NE(t.ToJson().Dump().find("\"value\": null"), std::string::npos);
}

TEST(EvalOptionsTest, KeysAreCheckedAndMiniatureScales) {
    Config config;
    config.Set("eval.slm_scale=0.5");
    EvalOptions e = ParseEvalOptions(config, false);
    EXPECT_DOUBLE_EQ(e.depthScale, 0.5);
    EXPECT_DOUBLE_EQ(e.pointsScale, 0.25);
    EXPECT_EQ(ScaledPoints(100000, e), 25000);
    RunOptions o = MiniatureOptions(DemoOptions(), e);
    EXPECT_EQ(o.slm.width, 960);
    EXPECT_EQ(o.slm.height, 540);
    EXPECT_DOUBLE_EQ(o.hologram.wrpDistance, 0.005);
    EXPECT_DOUBLE_EQ(o.hologram.dMax, 0.0045);
    for (const char* bad :
         {"eval.slm_scale=2", "eval.frames=[0]", "eval.points=[1.5]", "eval.experiments=[\"table9\"]",
          "eval.viewports=[17]", "eval.fig6_scene=\"bars\""}) {
        Config c;
        c.Set(bad);
        EXPECT_THROW(ParseEvalOptions(c, false), InputError) << bad;
    }
    Config full;
    EvalOptions f = ParseEvalOptions(full, true);
    EXPECT_EQ(f.slmScale, 1.0);
    EXPECT_EQ(f.frames.back(), 100);
    EXPECT_EQ(f.points.size(), 5u);
}

// Bad input: one line naming the key, exit status 2, nothing left in the output directory.
TEST(EvalCli, BadInputExitsTwoAndWritesNothing) {
    holo::testing::ScopedTempDir dir;
    for (auto [arguments, name] :
         {std::pair{"--set eval.frames=[0]", "eval.frames"}, std::pair{"--set eval.typo=1", "eval.typo"},
          std::pair{"--only table9", "table9"}}) {
        holo::testing::CommandRun run =
            holo::testing::RunHolo(fmt::format("eval {} --out {}", arguments, dir.File("out")));
        const std::string& out = run.out;
        EXPECT_EQ(run.status, 2) << out;
        EXPECT_NE(out.find(name), std::string::npos) << out;
        EXPECT_EQ(out.find('\n'), out.size() - 1) << out;
        EXPECT_FALSE(fs::exists(dir.File("out")) && !fs::is_empty(dir.File("out")));
    }
}

}  // namespace
}  // namespace holo
