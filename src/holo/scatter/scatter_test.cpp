#include "holo/scatter/scatter.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "holo/core/options.h"
#include "holo/scatter/viewport_math.h"
#include "holo/scene/load.h"
#include "holo/scene/test_scenes.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

namespace holo {
namespace {

RunOptions DefaultOptions() {
    Config config;
    return ParseRunOptions(config);
}

// Per point: 1 when a ray from the projection centre cannot reach it (something lies in
// between).
std::vector<uint8_t> HiddenFromPinhole(const RayTracer& tracer, const Camera& camera,
                                       const ScenePoints& points) {
    std::vector<Ray> rays(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        Vec3 o = camera.position;
        Vec3 d = Vec3(points.position[0][i], points.position[1][i], points.position[2][i]) - o;
        rays[i] = Ray{float(o.x), float(o.y), float(o.z), float(d.x), float(d.y), float(d.z), 0.0f, 0.999f};
    }
    std::vector<uint8_t> hidden(points.size());
    tracer.Occluded(rays, hidden);
    return hidden;
}

// Hidden points on the wall (z < -6.9) whose pinhole NDC x lies in [xMin, xMax].
int HiddenWallPoints(const RayTracer& tracer, const Camera& camera, const ScenePoints& points, double xMin,
                     double xMax) {
    std::vector<uint8_t> hidden = HiddenFromPinhole(tracer, camera, points);
    int count = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        Vec3 p(points.position[0][i], points.position[1][i], points.position[2][i]);
        double x = Project(camera, p).ndcX;
        count += hidden[i] && p.z < -6.9 && x >= xMin && x <= xMax;
    }
    return count;
}

struct Fixture {
    Scene scene;
    RunOptions options = DefaultOptions();
    Camera camera;
    Lighting lighting;
    std::unique_ptr<RayTracer> tracer;

    explicit Fixture(Scene s, const std::string& scatter = "raycast") : scene(std::move(s)) {
        Config config;
        config.Set("render.scatter=" + scatter);
        options = ParseRunOptions(config);
        camera = ResolveCamera(scene, options.scene, options.slm);
        lighting = MakeLighting(scene, options.scene, camera);
        tracer = std::make_unique<RayTracer>(scene);
    }
    ScenePoints Scatter(int64_t n, int frame = 0) const {
        Scatterer scatterer(scene, *tracer, camera, lighting, options.render, options.slm);
        return scatterer.Scatter(frame, n);
    }
};

// The wall between the two rectangles is hidden from the pinhole (by construction of
// HiddenGapScene) and seen through the aperture: raycast must put points there, gbuffer none.
// Measured (200000 samples, seed 1): raycast 499 wall points hidden from the pinhole, 1943
// points hidden from it in all (wall and the red rectangle's edge); gbuffer 0 and 0.
TEST(ScatterRaycast, ReachesWallHiddenFromPinholeWhereGbufferDoesNot) {
    Fixture raycast(testing::HiddenGapScene(), "raycast");
    ScenePoints points = raycast.Scatter(200000);
    int hiddenWall = HiddenWallPoints(*raycast.tracer, raycast.camera, points, -1, 1);
    std::vector<uint8_t> hidden = HiddenFromPinhole(*raycast.tracer, raycast.camera, points);
    int hiddenAll = int(std::count(hidden.begin(), hidden.end(), 1));
    EXPECT_GT(hiddenWall, 100);
    RecordProperty("hidden_wall", hiddenWall);
    RecordProperty("hidden_all", hiddenAll);

    Fixture gbuffer(testing::HiddenGapScene(), "gbuffer");
    ScenePoints gpoints = gbuffer.Scatter(200000);
    ASSERT_GT(gpoints.size(), 100000u);
    std::vector<uint8_t> ghidden = HiddenFromPinhole(*gbuffer.tracer, gbuffer.camera, gpoints);
    EXPECT_EQ(std::count(ghidden.begin(), ghidden.end(), 1), 0);
}

// The demo scene (assets/, scene/demo.cpp): wall points hidden from the pinhole whose
// pinhole projection falls between the bunnies (NDC x in [-0.05, 0.1], where the green
// bunny's right flank meets the red one's left) are the wall seen only from the aperture.
// Measured: 152 of 100000 points (seed 1).
TEST(ScatterRaycast, DemoSceneShowsWallBetweenBunnies) {
    Fixture demo(DemoScene(LoadOptions{false}), "raycast");
    ScenePoints points = demo.Scatter(100000);
    EXPECT_EQ(points.size(), 100000u);  // the wall fills the view
    int hidden = HiddenWallPoints(*demo.tracer, demo.camera, points, -0.05, 0.1);
    EXPECT_GT(hidden, 20);
    RecordProperty("hidden_between", hidden);
}

// A wall filling the view: every ray hits, so image samples are the points' ndc.
Scene WallScene() {
    Scene scene;
    scene.source = "wall test scene";
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    testing::AddQuad(scene, -50, 50, -50, 50, -5, white);
    scene.camera = SceneCamera{{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 40.0};
    return scene;
}

double ChiSquare(const std::vector<double>& observed, const std::vector<double>& expected) {
    double chi2 = 0.0;
    for (std::size_t k = 0; k < observed.size(); ++k)
        chi2 += (observed[k] - expected[k]) * (observed[k] - expected[k]) / expected[k];
    return chi2;
}

std::vector<double> Histogram(const ScenePoints& points, int bx, int by) {
    std::vector<double> counts(std::size_t(bx) * by, 0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
        int x = std::min(bx - 1, int((points.ndcX[i] + 1.0f) * 0.5f * bx));
        int y = std::min(by - 1, int((points.ndcY[i] + 1.0f) * 0.5f * by));
        counts[std::size_t(y) * bx + x] += 1.0;
    }
    return counts;
}

// Chi-square over 16 x 9 cells (143 degrees of freedom): below 201.0, its 99.9th percentile
// (Wilson-Hilferty). Measured: 137.8 (uniform, 100000 points, seed 1).
TEST(ScatterRaycast, UniformImagePositions) {
    Fixture wall(WallScene());
    ScenePoints points = wall.Scatter(100000);
    ASSERT_EQ(points.size(), 100000u);
    std::vector<double> expected(16 * 9, 100000.0 / (16 * 9));
    double chi2 = ChiSquare(Histogram(points, 16, 9), expected);
    EXPECT_LT(chi2, 201.0);
    RecordProperty("chi2", std::to_string(chi2));
    for (float w : points.weight) ASSERT_EQ(w, 1.0f);
    // Lens samples fill the circle of confusion: none outside, mean radius^2 = r_c^2 / 2.
    double sum = 0.0, rc = wall.camera.lensRadius;
    for (std::size_t i = 0; i < points.size(); ++i) {
        double r2 = double(points.lensX[i]) * points.lensX[i] + double(points.lensY[i]) * points.lensY[i];
        ASSERT_LE(r2, rc * rc * (1 + 1e-5));
        sum += r2;
    }
    EXPECT_NEAR(sum / points.size() / (rc * rc), 0.5, 0.005);  // standard error 0.0009
}

TEST(ScatterRaycast, StratifiedTakesOneSamplePerCell) {
    Fixture wall(WallScene());
    wall.options.render.imageSampling = "stratified";
    // 16 x 9 cells of 4 x 4 strata each: n = 64 x 36 = 2304 has exactly one sample per stratum.
    ScenePoints points = wall.Scatter(2304);
    ASSERT_EQ(points.size(), 2304u);
    std::vector<double> strata = Histogram(points, 64, 36);
    for (double c : strata) ASSERT_EQ(c, 1.0);
}

// The foveated density (gaze (0.3, -0.2), fovea radius 0.1, falloff 4): counts in 16 x 9
// cells against the density integrated over each cell (8 x 8 midpoint rule), chi-square
// below 201.0 (99.9th percentile, 143 degrees of freedom). Measured: 132.8. The mean weight
// 1 / (4 density) is 1 within 2 %; measured 1.0018.
TEST(ScatterRaycast, FoveatedPositionsFollowTheDensity) {
    Fixture wall(WallScene());
    wall.options.render.imageSampling = "foveated";
    wall.options.render.gaze = {0.3, -0.2};
    wall.options.render.foveaRadius = 0.1;
    wall.options.render.foveaFalloff = 4.0;
    constexpr int kPoints = 100000, kX = 16, kY = 9, kSub = 8;
    ScenePoints points = wall.Scatter(kPoints);
    ASSERT_EQ(points.size(), std::size_t(kPoints));
    ImageSampler sampler(wall.options.render, wall.camera.aspect);
    std::vector<double> expected(kX * kY);
    for (int cy = 0; cy < kY; ++cy)
        for (int cx = 0; cx < kX; ++cx) {
            double mass = 0.0;
            for (int sy = 0; sy < kSub; ++sy)
                for (int sx = 0; sx < kSub; ++sx) {
                    double x = -1.0 + (cx + (sx + 0.5) / kSub) * 2.0 / kX;
                    double y = -1.0 + (cy + (sy + 0.5) / kSub) * 2.0 / kY;
                    mass += sampler.FoveatedDensity(x, y);
                }
            expected[cy * kX + cx] = kPoints * mass * (4.0 / (kX * kY)) / (kSub * kSub);
        }
    double chi2 = ChiSquare(Histogram(points, kX, kY), expected);
    EXPECT_LT(chi2, 201.0);
    RecordProperty("chi2", std::to_string(chi2));
    double meanWeight = 0.0;
    for (float w : points.weight) meanWeight += w;
    meanWeight /= kPoints;
    EXPECT_NEAR(meanWeight, 1.0, 0.02);
    RecordProperty("mean_weight", std::to_string(meanWeight));
    // Denser at the gaze than at the far corner, by the acuity model's ratio.
    EXPECT_NEAR(sampler.FoveatedDensity(0.3, -0.2) / sampler.FoveatedDensity(-1, 1),
                1.0 / sampler.AcuityWeight(sampler.Eccentricity(-1, 1)), 1e-9);
}

// Two triangles of areas 1 and 3: the share of the first is 1/4 within 4 binomial standard
// deviations (137 of 100000). Measured: 25075. The samples do not change with the frame.
TEST(ScatterSurface, ProportionalToAreaAndStatic) {
    Scene scene;
    scene.source = "two triangles";
    uint32_t m = scene.AddMaterial({"grey", {0.5f, 0.5f, 0.5f}, -1});
    scene.AddMesh({0, 0, -3, 1, 0, -3, 0, 2, -3}, {0, 1, 2}, m);  // area 1
    scene.AddMesh({0, 0, -4, 3, 0, -4, 0, 2, -4}, {0, 1, 2}, m);  // area 3
    scene.camera = SceneCamera{{0.5, 0.5, 2}, {0.5, 0.5, -3}, {0, 1, 0}, 40.0};
    Fixture surface(std::move(scene), "surface");
    ScenePoints points = surface.Scatter(100000, 0);
    ASSERT_EQ(points.size(), 100000u);
    int first = 0;
    double meanX = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (points.position[2][i] > -3.5f) ++first, meanX += points.position[0][i];
    EXPECT_NEAR(first, 25000, 4 * 137);
    // Uniform inside the triangle: the mean is the centroid x = 1/3 (standard error 0.0015).
    EXPECT_NEAR(meanX / first, 1.0 / 3.0, 0.006);
    ScenePoints later = surface.Scatter(100000, 5);
    EXPECT_EQ(later.position[0], points.position[0]);
    RecordProperty("first", first);
}

// viewports:2 shades every view pixel and samples by luminance; the weights 1 / (n pdf)
// average to 1 when every pixel hits (measured 1.0056), and each point's weight times its
// luminance is the same constant sum / N.
TEST(ScatterViewports, SamplesByLuminanceWithCompensatingWeights) {
    Fixture viewports(testing::HiddenGapScene(), "viewports:2");
    viewports.options.render.gbufferScale = 0.05;  // 96 x 54 views
    ScenePoints points = viewports.Scatter(20000);
    ASSERT_EQ(points.size(), 20000u);
    EXPECT_TRUE(points.shaded);
    double meanWeight = 0.0, product0 = -1.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        meanWeight += points.weight[i];
        double luminance =
            0.2126 * points.radiance[0][i] + 0.7152 * points.radiance[1][i] + 0.0722 * points.radiance[2][i];
        double product = luminance * points.weight[i];
        if (product0 < 0) product0 = product;
        ASSERT_NEAR(product, product0, 1e-4 * product0);
    }
    EXPECT_NEAR(meanWeight / points.size(), 1.0, 0.03);
    RecordProperty("mean_weight", std::to_string(meanWeight / points.size()));
    // The lens offsets are the four views' projection centres.
    for (std::size_t i = 0; i < points.size(); ++i) {
        bool found = false;
        for (int v = 0; v < 4; ++v) {
            ViewportLens lens = ViewportLensPosition(v, 4, viewports.camera.lensRadius);
            found |= std::abs(points.lensX[i] - lens.x) < 1e-6 && std::abs(points.lensY[i] - lens.y) < 1e-6;
        }
        ASSERT_TRUE(found) << i;
    }
}

// DESIGN.md "Scattering": the multi-viewport views sample the circle of confusion. Every view
// lies inside it for every K (the square grid of old put the corner views of K >= 4 outside:
// K = 4's corners at 1.06 r_c); they come in antipodal pairs, so their centroid is the
// projection centre (within 1e-12 r_c; a plain sunflower's was off by 0.16 r_c at K = 2); and
// each stands for an equal area: the mean of radius^2 is that of the uniform disk, r_c^2 / 2
// (less 1 / (2 N^2) for odd N, whose centre view stands for the innermost 1 / N).
// viewports:K's distribution in its blocked order (viewport_math.h, which the device follows)
// against the plain running sum in long double: non-decreasing, the first block's entries the
// running sums themselves (bit for bit), every entry within 1e-15 of the total of the plain
// sum, the total returned as the last entry; on 100,000 luminances with zeros (misses) among
// them, and on fewer than one block and none.
TEST(ScatterViewports, BlockedDistributionIsTheRunningSum) {
    std::vector<double> luminance(100000);
    uint64_t state = 7;
    for (double& l : luminance) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        l = (state >> 60) < 3 ? 0.0 : double(state >> 11) * 0x1p-53 * 0.8;
    }
    for (std::size_t n : {std::size_t(0), std::size_t(100), luminance.size()}) {
        std::vector<double> cdf(luminance.begin(), luminance.begin() + std::ptrdiff_t(n));
        const double total = ViewCdf(cdf);
        long double running = 0.0L;
        double plain = 0.0, worst = 0.0;
        for (std::size_t q = 0; q < n; ++q) {
            running += luminance[q];
            plain += luminance[q];
            if (q < HOLO_VIEW_CDF_BLOCK) {
                ASSERT_EQ(cdf[q], plain) << q;
            }
            if (q > 0) {
                ASSERT_GE(cdf[q], cdf[q - 1]) << q;
            }
            worst = std::max(worst, double(std::fabs(cdf[q] - running)));
        }
        EXPECT_EQ(total, n ? cdf[n - 1] : 0.0);
        EXPECT_LE(worst, 1e-15 * double(running)) << n;
        fmt::print("{} luminances: largest difference from the running sum {:.3g} of the total\n", n,
                   n ? worst / double(running) : 0.0);
    }
}

TEST(ScatterViewports, ViewsFillTheCircleOfConfusionEvenly) {
    const double rc = 0.0711;
    EXPECT_EQ(ViewportLensPosition(0, 1, rc).x, 0.0);
    EXPECT_EQ(ViewportLensPosition(0, 1, rc).y, 0.0);
    for (int k = 2; k <= 16; ++k) {
        const int n = k * k;
        double cx = 0.0, cy = 0.0, meanRadius2 = 0.0;
        for (int v = 0; v < n; ++v) {
            ViewportLens lens = ViewportLensPosition(v, n, rc);
            const double radius2 = (lens.x * lens.x + lens.y * lens.y) / (rc * rc);
            ASSERT_LT(radius2, 1.0) << "K " << k << " view " << v;
            cx += lens.x / n, cy += lens.y / n, meanRadius2 += radius2 / n;
        }
        EXPECT_LT(std::hypot(cx, cy), 1e-12 * rc) << "K " << k;
        EXPECT_NEAR(meanRadius2, 0.5 - (n % 2 ? 0.5 / (double(n) * n) : 0.0), 1e-12) << "K " << k;
    }
}

// The surface baseline's weights make it unbiased in image space: E[w 1(in image)] is the
// fraction of the image the surfaces cover, whatever their distance or slant. A facing wall
// and a floor slanted at 60 degrees, each covering the whole image: the mean of w over the
// samples that land in the image is 1: measured 1.035 and 1.016 (about 3200 of the 400000
// samples land in the image, a standard error of 1.8%; tolerance 6%, 3.3 of them).
// Unweighted, far and grazing parts got more samples
// per image area and came out brighter.
TEST(ScatterSurface, WeightsGiveUniformImageDensity) {
    for (double slant : {0.0, 60.0}) {
        Scene scene;
        scene.source = "wall";
        uint32_t m = scene.AddMaterial({"grey", {0.5f, 0.5f, 0.5f}, -1});
        // A 40 x 40 quad through (0, 0, -5), tilted about the x axis by `slant` degrees.
        const double a = slant * kPi / 180.0, h = 20.0;
        auto corner = [&](double x, double y) {
            return std::array<float, 3>{float(x), float(y * std::cos(a)), float(-5.0 - y * std::sin(a))};
        };
        std::vector<float> vertices;
        for (auto [x, y] : {std::pair{-h, -h}, std::pair{h, -h}, std::pair{h, h}, std::pair{-h, h}}) {
            auto c = corner(x, y);
            vertices.insert(vertices.end(), c.begin(), c.end());
        }
        scene.AddMesh(vertices, {0, 1, 2, 0, 2, 3}, m);
        scene.camera = SceneCamera{{0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 30.0};
        Fixture surface(std::move(scene), "surface");
        const int n = 400000;
        ScenePoints points = surface.Scatter(n, 0);
        double sum = 0.0;
        for (std::size_t i = 0; i < points.size(); ++i)
            if (std::abs(points.ndcX[i]) <= 1.0f && std::abs(points.ndcY[i]) <= 1.0f) sum += points.weight[i];
        EXPECT_NEAR(sum / n, 1.0, 0.06) << "slant " << slant;
        RecordProperty(fmt::format("image_weight_{}", int(slant)), std::to_string(sum / n));
    }
}

TEST(ScatterRaycast, SameSeedSameRaysAndFrameChangesThem) {
    Fixture wall(WallScene());
    ScenePoints a = wall.Scatter(5000, 0), b = wall.Scatter(5000, 0), c = wall.Scatter(5000, 1);
    EXPECT_EQ(a.ndcX, b.ndcX);
    EXPECT_EQ(a.lensY, b.lensY);
    EXPECT_NE(a.ndcX, c.ndcX);
}

}  // namespace
}  // namespace holo

namespace holo {
namespace {

TEST(ScatterOptions, MethodsAndBadValuesNameTheKey) {
    Config config =
        Config::FromString("[render]\nscatter = \"viewports:4\"\npoint_phase = \"zero\"\n", "s.toml");
    RunOptions o = ParseRunOptions(config);
    EXPECT_EQ(o.render.scatterMethod, ScatterMethod::Viewports);
    EXPECT_EQ(o.render.viewportGrid, 4);
    EXPECT_EQ(o.render.pointPhase, PointPhase::Zero);
    for (const char* bad : {"render.scatter=viewports:0", "render.scatter=viewports:x",
                            "render.scatter=raytrace", "render.point_phase=half", "render.gbuffer_scale=0",
                            "render.gaze=[2, 0]", "scene.ambient=[-1, 0, 0]"}) {
        Config c;
        c.Set(bad);
        std::string key = std::string(bad).substr(0, std::string(bad).find('='));
        try {
            ParseRunOptions(c);
            ADD_FAILURE() << bad << " accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
        }
    }
}

}  // namespace
}  // namespace holo
