// Occlusion of disk segments against geometry built so that the answer is known.
#include "holo/splat/occlusion.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>

#include "holo/scene/test_scenes.h"
#include "holo/util/random.h"

namespace holo {
namespace {

using holo::testing::AddQuad;

// The camera at the origin looking down -z, with the Luna's red circle of confusion.
Camera TestCamera() { return LookAtCamera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 20.0, 16.0 / 9.0, 0.0711); }

ScenePoints OnePoint(Vec3 position, Vec3 normal) {
    ScenePoints points;
    points.resize(1);
    for (int k = 0; k < 3; ++k) {
        points.position[k][0] = float(k == 0 ? position.x : k == 1 ? position.y : position.z);
        points.normal[k][0] = float(k == 0 ? normal.x : k == 1 ? normal.y : normal.z);
    }
    return points;
}

uint16_t MaskOf(const Scene& scene, const ScenePoints& points, uint64_t frame, OcclusionStats* stats = nullptr,
               const uint8_t* channels = nullptr, std::array<double, 3> cone = {0.0, 0.0, 0.0}) {
    RayTracer tracer(scene);
    std::vector<uint16_t> masks;
    OcclusionSettings settings;
    settings.frame = frame;
    settings.coneRadius = cone;
    OcclusionStats s = ComputeSegmentMasks(tracer, TestCamera(), points, channels, settings, masks);
    if (stats) *stats = s;
    EXPECT_EQ(masks.size(), points.size());
    return masks[0];
}

TEST(Occlusion, PointInFrontOfNothingKeepsAllSegments) {
    Scene scene;
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(scene, -2, 2, -2, 2, -5, white);  // the wall the point lies on
    for (uint64_t frame = 0; frame < 8; ++frame) {
        OcclusionStats stats;
        EXPECT_EQ(MaskOf(scene, OnePoint({0.1, -0.2, -5}, {0, 0, 1}), frame, &stats), kAllSegments);
        EXPECT_EQ(stats.rays, 16u);
        EXPECT_EQ(stats.segmentsCulled, 0u);
    }
}

TEST(Occlusion, EdgeHidesExactlyTheSegmentsOfItsSideOfTheAperture) {
    // An opaque half-plane x >= 0 at z = -1 between the camera and a point at (0, 0, -5): a ray
    // towards the aperture location (lx, ly, 0) crosses z = -1 at x = 0.8 lx, so it is blocked
    // exactly when lx > 0, the segments whose angles lie in (-90, 90) degrees: 0-3 and 12-15.
    // Whatever the jitter inside each segment, the answer is the same.
    Scene scene;
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(scene, -2, 2, -2, 2, -5, white);
    AddQuad(scene, 0, 2, -2, 2, -1, white);
    const uint16_t expected = 0x0FF0;  // segments 4..11 visible
    for (uint64_t frame = 0; frame < 16; ++frame) {
        OcclusionStats stats;
        EXPECT_EQ(MaskOf(scene, OnePoint({0, 0, -5}, {0, 0, 1}), frame, &stats), expected) << "frame " << frame;
        EXPECT_EQ(stats.segmentsCulled, 8u);
    }
    // The same edge along x (a half-plane y >= 0) hides the aperture's upper half, angles
    // (0, 180) degrees: segments 0-7.
    Scene above;
    white = above.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(above, -2, 2, -2, 2, -5, white);
    AddQuad(above, -2, 2, 0, 2, -1, white);
    for (uint64_t frame = 0; frame < 16; ++frame)
        EXPECT_EQ(MaskOf(above, OnePoint({0, 0, -5}, {0, 0, 1}), frame), 0xFF00) << "frame " << frame;
}

TEST(Occlusion, ApertureBehindTheOwnSurfaceIsCulled) {
    // A point on a surface facing +x: the half of the aperture with lx < 0 lies behind that
    // surface (segments 4..11), so only segments 0-3 and 12-15 stay.
    Scene scene;
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(scene, -2, 2, -2, 2, -9, white);
    for (uint64_t frame = 0; frame < 8; ++frame)
        EXPECT_EQ(MaskOf(scene, OnePoint({0, 0, -5}, {1, 0, 0}), frame), 0xF00F);
}

TEST(Occlusion, ApertureLocationsLieOnTheirSegments) {
    Camera camera = TestCamera();
    for (int s = 0; s < kDiskSegments; ++s)
        for (double u : {0.01, 0.5, 0.99})
            for (double v : {0.01, 0.5, 0.99}) {
                Vec3 l = SegmentApertureLocation(camera, camera.lensRadius, s, u, v) - camera.position;
                double x = Dot(l, camera.right), y = Dot(l, camera.up);
                EXPECT_NEAR(std::sqrt(x * x + y * y), camera.lensRadius * std::sqrt(u), 1e-12);
                EXPECT_EQ(SegmentOfOffset(x, y), s) << "segment " << s << " u " << u << " v " << v;
            }
}

// The SIMD aperture locations (SegmentApertureTargets, Highway's double sine and cosine) against
// the scalar SegmentApertureLocation rounded to float, on 20000 points' worth of random jitters,
// cones and tilted cameras placed away from the origin: equal coordinates but for a few that a
// 3-ulp difference of a double moves across a float rounding boundary, and those by one float
// ulp. Measured: 0 of 960000 coordinates differ.
TEST(Occlusion, SimdApertureLocationsAreTheScalarOnes) {
    FrameRandom random{7, 3};
    uint64_t differ = 0, total = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        const uint64_t base = uint64_t(trial) * 64;
        const double r = 0.2 + 0.8 * random.Uniform(base, RandomPurpose::Occlusion);
        const Camera camera = LookAtCamera({0.3 * r, -0.1, 0.5 + r}, {0.05, 0.02 * r, -1.0}, {0.1 * r, 1, 0}, 20.0,
                                           16.0 / 9.0, 0.0711 * r);
        const double cone = camera.lensRadius * (0.5 + r);
        float u[kDiskSegments], v[kDiskSegments], t[3][kDiskSegments];
        for (int s = 0; s < kDiskSegments; ++s) {
            const uint64_t bits = random.Bits(base + 1 + uint64_t(s), RandomPurpose::Occlusion);
            u[s] = UnitFloatHigh(bits), v[s] = UnitFloatLow(bits);
        }
        SegmentApertureTargets(camera, cone, u, v, t[0], t[1], t[2]);
        for (int s = 0; s < kDiskSegments; ++s) {
            const Vec3 l = SegmentApertureLocation(camera, cone, s, double(u[s]), double(v[s]));
            const float scalar[3] = {float(l.x), float(l.y), float(l.z)};
            for (int k = 0; k < 3; ++k) {
                ++total;
                if (t[k][s] == scalar[k]) continue;
                ++differ;
                EXPECT_EQ(std::abs(t[k][s] - scalar[k]), std::abs(std::nextafter(scalar[k], 2.0f * t[k][s]) - scalar[k]))
                    << "segment " << s << " axis " << k;
            }
        }
    }
    std::printf("SIMD aperture locations: %llu of %llu coordinates differ from the scalar ones\n",
                (unsigned long long)differ, (unsigned long long)total);
    EXPECT_LE(double(differ), 1e-5 * double(total)) << differ << " of " << total;
}

TEST(Occlusion, EachChannelAndRadiusScaleTestsItsOwnCone) {
    // DESIGN.md "Occlusion": the disk edge of channel k at radius scale r leaves the point at
    // tan(alpha) = r tan(theta_k), so its segments are tested against that cone, not the red
    // circle of confusion. An opaque half-plane x >= 0.8 L at z = -1 between the camera and a
    // point at (0, 0, -5) blocks exactly the aperture locations with lx >= L. With
    // L = 0.055: red's cone at r = 1 (0.0711) reaches past it in segments 0, 1, 14 and 15
    // (angles within 39 degrees of +x), green's (0.0579) and blue's (0.0501) never do; at
    // r = 1/4 no cone does (red 0.0178). Before, every channel used the red cone at any r, so
    // blue and r = 1/4 points lost those segments whenever a jitter reached past the edge.
    const SlmSpec slm;  // holoeye-luna: 4.5 um, 638 / 520 / 450 nm
    const double edge = 0.055;
    Scene scene;
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(scene, -2, 2, -2, 2, -5, white);
    AddQuad(scene, 0.8 * edge, 2, -2, 2, -1, white);
    const ScenePoints point = OnePoint({0, 0, -5}, {0, 0, 1});
    for (double r : {1.0, 0.25}) {
        const std::array<double, 3> cone = OcclusionConeRadii(slm, r);
        for (uint8_t channel = 0; channel < 3; ++channel) {
            const bool reaches = cone[channel] > edge;
            uint16_t everCulled = 0;
            for (uint64_t frame = 0; frame < 64; ++frame)
                everCulled |= uint16_t(~MaskOf(scene, point, frame, nullptr, &channel, cone));
            if (reaches) {
                EXPECT_NE(everCulled, 0) << "channel " << int(channel) << " r " << r;
                EXPECT_EQ(everCulled & ~0xC003, 0) << "channel " << int(channel) << " r " << r;
            } else {
                EXPECT_EQ(everCulled, 0) << "channel " << int(channel) << " r " << r;
            }
        }
    }
}

TEST(Occlusion, SelfOcclusionUsesTheGeometricNormal) {
    // A flat wall facing the camera whose interpolated shading normal tilts to within 0.3
    // degrees of +x (as at a smoothed silhouette): a ray towards the aperture location
    // (lx, ly, 0) makes lx + 0.025 with that normal, so the shading normal would put the
    // aperture's part lx < -0.025 behind the surface; the face itself sees the whole aperture.
    Scene scene;
    uint32_t white = scene.AddMaterial({"white", {0.8f, 0.8f, 0.8f}, -1});
    AddQuad(scene, -2, 2, -2, 2, -5, white);
    ScenePoints point = OnePoint({0, 0, -5}, {std::sqrt(1.0 - 0.005 * 0.005), 0, 0.005});
    EXPECT_NE(MaskOf(scene, point, 0), kAllSegments);  // without a geometric normal: culled
    point.geometricNormal[2][0] = 1.0f;
    for (uint64_t frame = 0; frame < 8; ++frame) EXPECT_EQ(MaskOf(scene, point, frame), kAllSegments);
}

// sqrt(16 / v): 1 with every segment visible, 4 with one, 0 with none (the point shows
// nowhere), and the weighted intensity times the visible fraction is 1 for every v.
TEST(Occlusion, VisibilityWeightUndoesTheVisibleFraction) {
    EXPECT_FLOAT_EQ(VisibilityWeight(0xffff), 1.0f);
    EXPECT_FLOAT_EQ(VisibilityWeight(0x0100), 4.0f);
    EXPECT_EQ(VisibilityWeight(0), 0.0f);
    for (int v = 1; v <= kDiskSegments; ++v) {
        const uint16_t mask = uint16_t((1u << v) - 1u);
        const float w = VisibilityWeight(mask);
        EXPECT_NEAR(w * w * float(v) / float(kDiskSegments), 1.0f, 1e-6f) << v;
    }
    std::vector<uint16_t> masks{0xffff, 0x000f, 0};
    std::vector<float> amplitude{0.5f, 0.5f, 0.5f};
    ApplyVisibilityWeights(masks, amplitude);
    EXPECT_FLOAT_EQ(amplitude[0], 0.5f);
    EXPECT_FLOAT_EQ(amplitude[1], 1.0f);
    EXPECT_EQ(amplitude[2], 0.0f);
}

// occlusion_math.h's weight (double, rounded to float, so that a device's double sqrt a few
// ulps off gives the same float) is the float sqrt(16.0f / v) the CPU computed before it was
// shared with prepare.comp, to the bit, for every one of the 65536 masks.
TEST(Occlusion, VisibilityWeightIsTheFloatSquareRootForEveryMask) {
    int differ = 0;
    for (uint32_t mask = 0; mask <= 0xffffu; ++mask) {
        const int visible = std::popcount(uint16_t(mask));
        const float expected = visible ? std::sqrt(float(kDiskSegments) / float(visible)) : 0.0f;
        differ += std::bit_cast<uint32_t>(VisibilityWeight(uint16_t(mask))) != std::bit_cast<uint32_t>(expected);
    }
    EXPECT_EQ(differ, 0);
}

}  // namespace
}  // namespace holo
