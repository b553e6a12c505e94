// The defocus-aware reference (defocus_reference.h): the pinhole image in focus, a point blurred
// to the disk that geometric optics predicts per channel, the blur's energy, and occlusion.
#include "holo/eval/defocus_reference.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "holo/eval/evaluation.h"
#include "holo/project/pipeline.h"
#include "holo/project/project.h"
#include "holo/util/config.h"

namespace holo {
namespace {

// A small SLM of the Luna's pitch and wavelengths; d' in [0.5, 4] mm over view depths [1, 2].
RunOptions SyntheticOptions(int width, int height) {
    Config config;
    RunOptions o = ParseRunOptions(config);
    o.slm.width = width, o.slm.height = height;
    o.scene.dNear = 1.0, o.scene.dFar = 2.0;
    o.hologram.dMin = 0.5e-3, o.hologram.dMax = 4e-3;
    return o;
}

// The view depth whose Eq. 4 remap is dPrime (bisection; S is monotonic).
double ViewDepthFor(const RunOptions& o, double dPrime) {
    double lo = o.scene.dNear, hi = o.scene.dFar;
    for (int k = 0; k < 100; ++k) {
        double mid = 0.5 * (lo + hi);
        (RemapDepth(mid, o.scene.dNear, o.scene.dFar, o.hologram.dMin, o.hologram.dMax) < dPrime ? lo : hi) =
            mid;
    }
    return 0.5 * (lo + hi);
}

PinholeLayer EmptyLayer(int width, int height) {
    PinholeLayer layer;
    for (RealPlane& p : layer.radiance.channel) p = RealPlane(width, height);
    layer.viewDepth = RealPlane(width, height);
    layer.hit.assign(std::size_t(width) * height, 0);
    return layer;
}

void SetPixel(PinholeLayer& layer, const RunOptions& o, int i, int j, double dPrime, float value) {
    std::size_t p = std::size_t(j) * o.slm.width + i;
    layer.hit[p] = 1;
    layer.viewDepth.data[p] = float(ViewDepthFor(o, dPrime));
    for (RealPlane& c : layer.radiance.channel) c.data[p] = value;
}

// A reference whose front layer is a plane at depth dPrime with radiance value(i, j).
template <typename F>
PinholeReference Plane(const RunOptions& o, double dPrime, F value) {
    PinholeReference r;
    r.front = EmptyLayer(o.slm.width, o.slm.height);
    r.back = EmptyLayer(o.slm.width, o.slm.height);
    for (int j = 0; j < o.slm.height; ++j)
        for (int i = 0; i < o.slm.width; ++i) SetPixel(r.front, o, i, j, dPrime, value(i, j));
    return r;
}

double Sum(const RealPlane& p) {
    double s = 0.0;
    for (float v : p.data) s += v;
    return s;
}

// Radius of the disk a point was blurred into, from the second moment about its centroid: a
// uniform disk of radius R has E[rho^2] = R^2 / 2, and assigning its light to the nearest pixel
// centre adds 1/12 per axis.
struct Blob {
    double x, y, radius, farthest;
};
Blob Measure(const RealPlane& p) {
    double s = 0, sx = 0, sy = 0;
    for (int j = 0; j < p.height; ++j)
        for (int i = 0; i < p.width; ++i) s += p(i, j), sx += p(i, j) * i, sy += p(i, j) * j;
    Blob b{sx / s, sy / s, 0.0, 0.0};
    double m2 = 0;
    for (int j = 0; j < p.height; ++j)
        for (int i = 0; i < p.width; ++i) {
            double r2 = (i - b.x) * (i - b.x) + (j - b.y) * (j - b.y);
            m2 += p(i, j) * r2;
            if (p(i, j) > 0) b.farthest = std::max(b.farthest, std::sqrt(r2));
        }
    b.radius = std::sqrt(2.0 * (m2 / s - 1.0 / 6.0));
    return b;
}

// Predicted blur: |d' - d'_f| tan(alpha) / p, sin(alpha) = fraction lambda / (2 p).
double PredictedRadius(const RunOptions& o, int c, double defocus, double fraction) {
    return defocus * std::tan(std::asin(fraction * o.slm.SinThetaMax(c))) / o.slm.pitch;
}

// In focus the reference is the pinhole image, bit for bit: a textured plane on the focus plane
// (with a second layer behind it that must not show), and the demo scene seen through a pupil
// too small to move any pixel by half a pixel. Both measured exact (EXPECT_EQ on the planes).
TEST(DefocusReference, InFocusIsThePinhole) {
    RunOptions o = SyntheticOptions(64, 48);
    PinholeReference r = Plane(o, 1.5e-3, [](int i, int j) { return float((i * 7 + j * 13) % 17) / 17.0f; });
    for (int j = 0; j < 48; ++j)
        for (int i = 0; i < 64; ++i) SetPixel(r.back, o, i, j, 3.5e-3, 1.0f);
    Pupil pupil{0.0, 0.0, 0.25};
    DefocusImage d = RenderDefocusReference(r, o, {1.5e-3, &pupil});
    for (int c = 0; c < 3; ++c) EXPECT_EQ(d.image.channel[c].data, r.front.radiance.channel[c].data) << c;

    // The demo scene (256 x 144 miniature), focused on the wall: pixels on the wall's plane far
    // from the bunnies are unchanged; with a pupil of 1e-4 of the band nothing moves.
    Config config;
    config.Set("eval.slm_scale=0.13333333333333333");
    Config defaults;
    RunOptions demo = MiniatureOptions(ParseRunOptions(defaults), ParseEvalOptions(config, false));
    PointPipeline pipeline(demo);
    PinholeReference reference = RenderPinholeReference(pipeline, demo);
    const double focus = MedianRemappedDepth(reference, demo);
    Pupil tiny{0.0, 0.0, 1e-4};
    DefocusImage sharp = RenderDefocusReference(reference, demo, {focus, &tiny});
    for (int c = 0; c < 3; ++c)
        EXPECT_EQ(sharp.image.channel[c].data, reference.front.radiance.channel[c].data);
    DefocusImage blurred = RenderDefocusReference(reference, demo, {focus, &pupil});
    std::size_t same = 0;
    for (std::size_t p = 0; p < blurred.image.channel[1].size(); ++p)
        same += blurred.image.channel[1].data[p] == reference.front.radiance.channel[1].data[p];
    // Measured: 30228 of 36864 pixels (82%) unchanged, the bunnies and the wall around them
    // blurred; green blur radius at most 2.58 pixels, 21 directions. The blur keeps the scene's
    // energy: measured ratios 0.99973, 0.99990, 0.99984 (r, g, b; occlusion moves a little light:
    // the blurred bunnies cover some wall, their silhouettes uncover wall from the deeper
    // layers); tolerance 1%.
    RecordProperty("unchanged", fmt::format("{} of {}", same, blurred.image.channel[1].size()));
    RecordProperty(
        "green", fmt::format("{} directions, blur {:.2f} px", blurred.samples[1], blurred.maxBlurPixels[1]));
    EXPECT_GT(same, blurred.image.channel[1].size() / 2);
    EXPECT_LT(same, blurred.image.channel[1].size());
    for (int c = 0; c < 3; ++c) {
        const double ratio = Sum(blurred.image.channel[c]) / Sum(reference.front.radiance.channel[c]);
        RecordProperty(fmt::format("demo_energy_c{}", c), fmt::format("{:.5f}", ratio));
        EXPECT_NEAR(ratio, 1.0, 0.01) << c;
    }
}

// A bright pixel 2 mm behind the focus plane, on a black plane at its depth, blurs to a disk of
// the radius geometric optics predicts, per channel (its theta_k), with the energy kept:
// pupil 0.25 of the band on axis (R = 7.88, 6.42, 5.56 pixels for r, g, b), off axis at
// cx = 0.5 (the disk moves by the chief ray's parallax, 2 mm tan(asin(0.5 sin theta_k)) / p),
// and disks of radius scale 1/8, whose cone (r tan theta_k) is narrower than the pupil.
// Measured (195, 130, 97 directions on axis): radii 7.916, 6.431, 5.544 against 7.878, 6.420,
// 5.556 on axis; 7.859, 6.384, 5.590 off axis; 4.013, 3.358, 2.891 against 3.948, 3.215, 2.781
// at r = 1/8 (within 0.15 pixel); centroids within 0.13 pixel of the prediction (off axis
// 63.795 against 63.763 for red); farthest lit pixel at most R + 0.36; energy 1 to 1e-7.
// Tolerances: radius and centre within a pixel (the issue's), farthest lit pixel R + 1.5,
// energy 1%.
TEST(DefocusReference, PointBlursToTheDiskOfItsDefocus) {
    RunOptions o = SyntheticOptions(96, 96);
    const double focus = 1.0e-3, depth = 3.0e-3, defocus = depth - focus;
    PinholeReference r = Plane(o, depth, [](int i, int j) { return i == 48 && j == 40 ? 1.0f : 0.0f; });
    struct Case {
        double cx, radius, radiusScale;
    };
    for (Case k : {Case{0.0, 0.25, 1.0}, Case{0.5, 0.25, 1.0}, Case{0.0, 0.25, 0.125}}) {
        Pupil pupil{k.cx, 0.0, k.radius};
        DefocusImage d = RenderDefocusReference(r, o, {focus, &pupil, k.radiusScale});
        for (int c = 0; c < 3; ++c) {
            const double predicted = k.radiusScale < k.radius
                                         ? defocus * k.radiusScale * o.slm.TanThetaMax(c) / o.slm.pitch
                                         : PredictedRadius(o, c, defocus, k.radius);
            const double shift = PredictedRadius(o, c, defocus, k.cx);
            Blob b = Measure(d.image.channel[c]);
            const std::string label = fmt::format("cx {} r {} channel {}", k.cx, k.radiusScale, c);
            RecordProperty(
                fmt::format("cx{}_r{}_c{}", k.cx, k.radiusScale, c),
                fmt::format("radius {:.3f} predicted {:.3f}, centre ({:.3f}, {:.3f}) predicted ({:.3f}, 40), "
                            "farthest {:.2f}, energy {:.7f}, {} directions",
                            b.radius, predicted, b.x, b.y, 48 + shift, b.farthest, Sum(d.image.channel[c]),
                            d.samples[c]));
            EXPECT_NEAR(b.radius, predicted, 1.0) << label;
            EXPECT_NEAR(b.x, 48 + shift, 1.0) << label;
            EXPECT_NEAR(b.y, 40.0, 1.0) << label;
            EXPECT_LT(b.farthest, predicted + 1.5) << label;
            EXPECT_NEAR(Sum(d.image.channel[c]), 1.0, 0.01) << label;
        }
    }
}

// The blur keeps the energy of a textured patch (away from the border) 2 mm in front of the
// focus plane (the demo scene's is checked in InFocusIsThePinhole). Measured: ratio 1 to 1e-9
// (every direction moves the plane as a whole). Tolerance 1%.
TEST(DefocusReference, BlurKeepsTheEnergy) {
    RunOptions o = SyntheticOptions(96, 80);
    PinholeReference r = Plane(o, 3.0e-3, [](int i, int j) {
        return i >= 24 && i < 72 && j >= 20 && j < 60 ? float(((i * 31 + j * 17) % 23) / 23.0) : 0.0f;
    });
    Pupil pupil{0.0, 0.0, 0.25};
    DefocusImage d = RenderDefocusReference(r, o, {5.0e-3, &pupil});
    for (int c = 0; c < 3; ++c) {
        const double ratio = Sum(d.image.channel[c]) / Sum(r.front.radiance.channel[c]);
        RecordProperty(fmt::format("patch_c{}", c), fmt::format("{:.9f}", ratio));
        EXPECT_NEAR(ratio, 1.0, 0.01) << c;
    }
}

// Occlusion as depth of field has it. (1) An occluder on the focus plane in front of a blurred
// bright wall stays exactly as it is, to its last pixel: the wall's light aimed at it is blocked
// by it (a blur without depth order would spread the wall over its edge).
// (2) A blurred occluder in front of a wall in focus spreads over the wall and uncovers the wall
// behind its edge (the second layer): across the edge the image rises from the occluder's 0.1
// to the wall's 1, monotonically, and is about half way (0.55) at the edge.
// Measured: (1) every occluder pixel exactly 0.1; (2) from 8 pixels inside to 8 outside
// 0.100 0.100 0.100 0.128 0.183 0.245 0.328 0.412 0.502 | 0.585 0.688 0.765 0.848 0.910 0.972
// 1.000 1.000 (edge mean 0.544). Tolerances: exact for (1), edge 0.55 +- 0.15 for (2).
TEST(DefocusReference, OccluderIsNotHiddenByTheBlurredBackground) {
    RunOptions o = SyntheticOptions(96, 80);
    const int x0 = 30, x1 = 66, y0 = 20, y1 = 60;  // the occluder: [x0, x1) x [y0, y1)
    auto inside = [&](int i, int j) { return i >= x0 && i < x1 && j >= y0 && j < y1; };
    Pupil pupil{0.0, 0.0, 0.25};
    for (int blurredOccluder = 0; blurredOccluder < 2; ++blurredOccluder) {
        // A checkered wall to blur in (1), a uniform one in (2), whose profile is then monotonic.
        auto wall = [&](int i, int j) { return blurredOccluder || (i / 4 + j / 4) % 2 ? 1.0f : 0.6f; };
        const double occluderDepth = 1.0e-3, wallDepth = 3.0e-3;
        PinholeReference r;
        r.front = EmptyLayer(96, 80);
        r.back = EmptyLayer(96, 80);
        for (int j = 0; j < 80; ++j)
            for (int i = 0; i < 96; ++i) {
                if (inside(i, j)) {
                    SetPixel(r.front, o, i, j, occluderDepth, 0.1f);
                    SetPixel(r.back, o, i, j, wallDepth, wall(i, j));
                } else {
                    SetPixel(r.front, o, i, j, wallDepth, wall(i, j));
                }
            }
        const double focus = blurredOccluder ? wallDepth : occluderDepth;
        DefocusImage d = RenderDefocusReference(r, o, {focus, &pupil});
        const RealPlane& g = d.image.channel[1];
        if (!blurredOccluder) {
            double worst = 0.0;
            for (int j = y0; j < y1; ++j)
                for (int i = x0; i < x1; ++i) worst = std::max(worst, double(std::abs(g(i, j) - 0.1f)));
            RecordProperty("in_focus_occluder_max_error", fmt::format("{:g}", worst));
            EXPECT_EQ(worst, 0.0);
            // The wall next to the occluder is blurred only by itself: between its 0.6 and 1.
            for (int j = y0; j < y1; ++j) {
                EXPECT_GE(g(x0 - 1, j), 0.6f - 1e-5f);
                EXPECT_LE(g(x0 - 1, j), 1.0f + 1e-5f);
            }
        } else {
            // Row through the middle, from deep inside the occluder out across its left edge.
            const int j = (y0 + y1) / 2;
            EXPECT_EQ(g(x0 + 12, j), 0.1f);  // more than the blur radius (6.4 px) inside
            std::string profile;
            for (int i = x0 + 8; i >= x0 - 8; --i) {
                profile += fmt::format("{:.3f} ", g(i, j));
                if (i < x0 + 8) {
                    EXPECT_GE(g(i, j), g(i + 1, j) - 1e-6f) << i;
                }
            }
            RecordProperty("blurred_occluder_profile", profile);
            const double edge = 0.5 * (g(x0, j) + g(x0 - 1, j));
            EXPECT_NEAR(edge, 0.55, 0.15) << profile;
            EXPECT_EQ(g(x0 - 8, j), 1.0f);  // beyond the blur the wall is back
        }
    }
}

// Through a small off-axis pupil the reference is OffAxisReference's view (its limit): every
// surface moved by the parallax of the pupil's centre, the nearest winning. The demo scene,
// pupil of radius 1e-3 at cx = 0.75, focused on the wall. The two differ only where the
// footprints do (OffAxisReference moves each pixel's own unit interval, this joins neighbours
// on one surface) and where OffAxisReference's two layers run out (769 pixels it leaves
// uncovered, not compared). Measured: of 36095 pixels 35714, 35929, 35861 equal (r, g, b:
// 98.9%, 99.5%, 99.4%), mean |difference| 0.0059, 0.0013, 0.0007 of the mean. Tolerances: 98%
// equal, mean difference 1%.
TEST(DefocusReference, SmallOffAxisPupilIsTheOffAxisView) {
    Config config;
    config.Set("eval.slm_scale=0.13333333333333333");
    Config defaults;
    RunOptions demo = MiniatureOptions(ParseRunOptions(defaults), ParseEvalOptions(config, false));
    PointPipeline pipeline(demo);
    PinholeReference reference = RenderPinholeReference(pipeline, demo);
    const double focus = MedianRemappedDepth(reference, demo);
    Pupil pupil{0.75, 0.0, 1e-3};
    DefocusImage d = RenderDefocusReference(reference, demo, {focus, &pupil});
    OffAxisView view = OffAxisReference(reference, demo, 0.75, focus);
    for (int c = 0; c < 3; ++c) {
        std::size_t equal = 0, valid = 0, uncovered = 0;
        double difference = 0.0, total = 0.0;
        for (std::size_t p = 0; p < view.valid.size(); ++p) {
            const float a = d.image.channel[c].data[p], b = view.image.channel[c].data[p];
            if (!view.valid[p]) {
                ++uncovered;
                continue;
            }
            ++valid, equal += a == b, difference += std::abs(a - b), total += b;
        }
        RecordProperty(
            fmt::format("equal_c{}", c),
            fmt::format("{} of {} ({} uncovered by OffAxisReference), mean |difference| {:.4f} of the mean",
                        equal, valid, uncovered, difference / total));
        EXPECT_GT(double(equal), 0.98 * double(valid)) << c;
        EXPECT_LT(difference / total, 0.01) << c;
    }
}

}  // namespace
}  // namespace holo
