// Scene geometry against closed form: which beams a box raises, where a
// precipice stops returning, label distances.
#include "activelight/sim/renderer.h"
#include "activelight/sim/rig.h"
#include "activelight/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace activelight;
using namespace activelight::sim;

namespace {

Scenario still(ObstacleType type, double distance)
{
    Scenario s;
    s.surface = Surface::Indoor;
    s.speedKmh = 0.0;
    s.durationS = 1.0;
    s.vibration = 0.0;
    s.obstacle.type = type;
    s.obstacle.distanceM = distance;
    s.obstacle.lateralM = 0.05;
    return s;
}

// Independent slab test against the box volume above the floor.
bool slab(const cv::Vec3d& o, const cv::Vec3d& d, const cv::Vec3d& lo, const cv::Vec3d& hi, double& t)
{
    double t0 = 0.0, t1 = 1e9;
    for (int k = 0; k < 3; ++k) {
        const double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
    }
    t = t0;
    return t0 <= t1;
}

}  // namespace

TEST(Scene, BoxRaisesExactlyTheBeamsThatHitIt)
{
    const Scenario s = still(ObstacleType::Box, 2.4);
    const Layout layout = computeLayout(s);
    Scene scene(s, layout, 0.004);
    scene.terrain().ensure(1.5, 3.5, -1.0, 1.0);
    const vision::RigCalibration rig = buildRig(s.rig, 320, 240);
    const cv::Vec3d lo(2.4, 0.05 - 0.2, 0.0), hi(2.8, 0.05 + 0.2, 0.3);
    int raised = 0, checked = 0;
    for (const auto& d : rig.beamDirections) {
        double t = 0;
        const bool expect = slab(rig.laserOrigin, d, lo, hi, t);
        const cv::Vec3d p = rig.laserOrigin + t * d;
        if (expect && p[2] < 0.003) {
            continue;  // grazes the box's foot: below the floor's own roughness
        }
        const RayHit h = scene.castBeam(rig.laserOrigin, d, 10.0, 0.0);
        ASSERT_TRUE(h.hit);
        ++checked;
        if (expect) {
            ++raised;
            EXPECT_EQ(h.object, 0);
            EXPECT_NEAR(cv::norm(h.point - p), 0.0, 1e-6);
        } else {
            EXPECT_EQ(h.object, -1);
            EXPECT_LT(std::abs(h.point[2]), 0.003);
        }
    }
    EXPECT_GT(checked, 390);
    EXPECT_GT(raised, 20);
}

TEST(Scene, PrecipiceGivesNoReturnBeyondTheEdge)
{
    const Scenario s = still(ObstacleType::Precipice, 2.5);
    Scene scene(s, computeLayout(s), 0.004);
    scene.terrain().ensure(1.5, 3.5, -1.0, 1.0);
    const vision::RigCalibration rig = buildRig(s.rig, 320, 240);
    int lost = 0;
    for (int i = 0; i < rig.rows * rig.cols; ++i) {
        cv::Vec3d g;
        ASSERT_TRUE(flatGroundHit(rig, i, g));
        if (std::abs(g[0] - 2.5) < 0.01) {
            continue;
        }
        const RayHit h = scene.castBeam(rig.laserOrigin, rig.beamDirections[static_cast<size_t>(i)], 10.0, 0.0);
        EXPECT_EQ(h.hit, g[0] < 2.5) << "beam " << i << " flat x " << g[0];
        lost += h.hit ? 0 : 1;
    }
    EXPECT_GT(lost, 100);
}

TEST(Scene, PrimitivesIntersectAnalytically)
{
    Primitive p;
    p.centre = {3.0, 0.0};
    p.size = {0.4, 0.4, 0.5};
    const cv::Vec3d o(0.0, 0.0, 0.25), d(1.0, 0.0, 0.0);
    double t = 0;
    cv::Vec3d n;
    for (ObstacleType type : {ObstacleType::Box, ObstacleType::Cylinder, ObstacleType::Sphere}) {
        p.type = type;
        ASSERT_TRUE(intersectPrimitive(p, o, d, 0.0, 100.0, t, n)) << toString(type);
        const double expected = type == ObstacleType::Sphere
                                    ? 3.0 - std::sqrt(0.04 - (0.25 - 0.19) * (0.25 - 0.19))
                                    : 2.8;
        EXPECT_NEAR(t, expected, 1e-9) << toString(type);
        EXPECT_LT(n[0], -0.9) << toString(type);
    }
    p.type = ObstacleType::Cone;  // radius at z = 0.25 is 0.2 * (1 - 0.25 / 0.5) = 0.1
    ASSERT_TRUE(intersectPrimitive(p, o, d, 0.0, 100.0, t, n));
    EXPECT_NEAR(t, 2.9, 1e-9);
    EXPECT_FALSE(intersectPrimitive(p, cv::Vec3d(0, 0, 0.6), d, 0.0, 100.0, t, n));  // above the apex
}

TEST(Scene, LabelDistanceIsTheBoxFrontFace)
{
    Scenario s = still(ObstacleType::Box, 2.45);
    Renderer r(s);
    const RenderedFrame f = r.render();
    ASSERT_TRUE(f.truth.obstacle);
    EXPECT_EQ(f.truth.kind, "positive");
    ASSERT_TRUE(f.truth.distanceM);
    EXPECT_NEAR(*f.truth.distanceM, 2.45, 1e-6);
    // Every obstacle beam is one whose struck point is more than 8 cm up.
    for (const auto& b : f.beams) {
        EXPECT_EQ(b.obstacle, b.heightM > kObstacleThresholdM);
    }
}

TEST(Scene, LabelDistanceOfPrecipiceIsFirstLostBeam)
{
    Scenario s = still(ObstacleType::Precipice, 2.5);
    Renderer r(s);
    const RenderedFrame f = r.render();
    ASSERT_TRUE(f.truth.obstacle);
    EXPECT_EQ(f.truth.kind, "negative");
    ASSERT_TRUE(f.truth.distanceM);
    EXPECT_GE(*f.truth.distanceM, 2.5);
    EXPECT_LT(*f.truth.distanceM, 2.6);
}

TEST(Scene, ClearGroundHasNoObstacleAndMovingRoverReachesBox)
{
    Scenario s = still(ObstacleType::Box, 5.0);
    s.speedKmh = 7.2;  // 2 m/s
    s.durationS = 2.0;
    Renderer r(s);
    EXPECT_FALSE(r.render().truth.obstacle);  // box 5 m ahead, pattern ends at 3 m
    r.advance(1.2);                            // now 2.6 m ahead: far rows strike its face
    const RenderedFrame f = r.render();
    ASSERT_TRUE(f.truth.obstacle);
    EXPECT_NEAR(*f.truth.distanceM, 2.6, 1e-6);
    EXPECT_NEAR(r.pose().x, 2.4, 1e-9);
}
