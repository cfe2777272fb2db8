// Tests of the Detection -> wire message adapter: every field the console
// reads arrives, the dot grid row-major and complete.
#include "activelight.pb.h"
#include "activelight/agent/pipeline.h"

#include <gtest/gtest.h>

namespace activelight::agent {
namespace {

TEST(DetectionProto, EveryFieldTheConsoleReadsArrives)
{
    vision::Detection d;
    d.ready = true;
    d.obstacle = true;
    d.kind = vision::ObstacleKind::Positive;
    d.confidence = 0.75F;
    d.regions = {cv::Rect2f(10.0F, 20.0F, 30.0F, 40.0F)};
    d.distanceM = 1.5F;
    d.side = "left";
    d.rule = "step";
    d.pose.shift = cv::Point2f(1.25F, -2.5F);
    d.dots.rows = 2;
    d.dots.cols = 2;
    d.dots.metric = true;
    d.dots.height = {0.0F, 0.1F, 0.2F, 0.3F};
    d.dots.state = {vision::DotState::Found, vision::DotState::Missing, vision::DotState::Interpolated,
                    vision::DotState::Weak};
    d.dots.reference = {{1.0F, 1.0F}, {2.0F, 1.0F}, {1.0F, 2.0F}, {2.0F, 2.0F}};
    d.dots.measured = d.dots.reference;
    d.dots.hazard = {0, 1, 1, 0};
    d.stages = {{"match", 0.125}};
    d.detectMs = 0.5;
    const proto::Detection out = toProto(d, 42, "lattice");
    EXPECT_EQ(out.frame_index(), 42U);
    EXPECT_EQ(out.detector(), "lattice");
    EXPECT_TRUE(out.ready());
    EXPECT_TRUE(out.obstacle());
    EXPECT_EQ(out.kind(), proto::OBSTACLE_KIND_POSITIVE);
    EXPECT_FLOAT_EQ(out.confidence(), 0.75F);
    ASSERT_EQ(out.regions_size(), 1);
    EXPECT_FLOAT_EQ(out.regions(0).width(), 30.0F);
    EXPECT_TRUE(out.has_distance());
    EXPECT_FLOAT_EQ(out.distance_m(), 1.5F);
    EXPECT_EQ(out.side(), "left");
    EXPECT_EQ(out.rule(), "step");
    EXPECT_FLOAT_EQ(out.pose().shift().y(), -2.5F);
    EXPECT_EQ(out.dots().rows(), 2U);
    ASSERT_EQ(out.dots().state_size(), 4);
    EXPECT_EQ(out.dots().state(1), proto::DOT_STATE_MISSING);
    EXPECT_EQ(out.dots().state(3), proto::DOT_STATE_WEAK);
    ASSERT_EQ(out.dots().hazard_size(), 4);
    EXPECT_TRUE(out.dots().hazard(2));
    ASSERT_EQ(out.stages_size(), 1);
    EXPECT_EQ(out.stages(0).stage(), "match");
    EXPECT_DOUBLE_EQ(out.detect_ms(), 0.5);
    // No obstacle: no distance, no rule.
    const proto::Detection clear = toProto(vision::Detection{}, 43, "lattice");
    EXPECT_FALSE(clear.obstacle());
    EXPECT_FALSE(clear.has_distance());
    EXPECT_TRUE(clear.rule().empty());
}

}  // namespace
}  // namespace activelight::agent
