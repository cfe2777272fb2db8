// Robust common-motion fits of the lattice detector: a translation plus a
// small linear deformation (pitch changes the row spacing, roll tilts the
// rows) recovered from matched dots with outliers.
#include "activelight/vision/lattice.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

namespace activelight::vision {
namespace {

struct Field {
    std::vector<cv::Point2f> reference;
    std::vector<cv::Point2f> measured;
    std::vector<float> weights;
};

// A 20x20 lattice around (160, 130) moved by `motion` about `origin`; the
// dots of rows 15-19 in columns 5-11 (an obstacle) are raised by 6 px.
Field makeField(const RigMotion& motion, cv::Point2f origin, bool obstacle)
{
    Field f;
    cv::RNG rng(3);
    for (int r = 0; r < 20; ++r) {
        for (int c = 0; c < 20; ++c) {
            const cv::Point2f ref(40.0F + 12.0F * static_cast<float>(c), 200.0F - 7.0F * static_cast<float>(r));
            cv::Point2f m = ref + motion.displacement(ref, origin);
            m += cv::Point2f(static_cast<float>(rng.gaussian(0.15)), static_cast<float>(rng.gaussian(0.15)));
            if (obstacle && r >= 15 && c >= 5 && c <= 11) {
                m.y += 6.0F;
            }
            f.reference.push_back(ref);
            f.measured.push_back(m);
            f.weights.push_back(r < 12 ? 1.0F : 0.25F);
        }
    }
    return f;
}

TEST(LatticeMotion, RecoversTranslationAndDeformation)
{
    const cv::Point2f origin(154.0F, 160.0F);
    RigMotion truth;
    truth.shift = cv::Point2f(2.5F, -4.0F);
    // 3 % more row spacing and a 1 degree tilt.
    truth.linear = cv::Matx22f(0.0F, -0.017F, 0.017F, 0.03F);
    for (const bool obstacle : {false, true}) {
        const Field f = makeField(truth, origin, obstacle);
        const auto fit = robustRigMotion(f.reference, f.measured, f.weights, origin, 1.0F, 3.0F);
        ASSERT_TRUE(fit.has_value());
        // Every dot's predicted position within 0.3 px of the truth.
        for (const cv::Point2f ref : f.reference) {
            const cv::Point2f e = fit->displacement(ref, origin) - truth.displacement(ref, origin);
            ASSERT_LT(std::hypot(e.x, e.y), 0.3F) << "obstacle " << obstacle << " at " << ref;
        }
    }
}

TEST(LatticeMotion, ZeroPriorIsATranslationAndFewDotsFail)
{
    const cv::Point2f origin(154.0F, 160.0F);
    RigMotion truth;
    truth.shift = cv::Point2f(-1.0F, 3.0F);
    truth.linear = cv::Matx22f(0.0F, 0.0F, 0.0F, 0.03F);
    const Field f = makeField(truth, origin, false);
    const auto fit = robustRigMotion(f.reference, f.measured, f.weights, origin, 1.0F, 0.0F);
    ASSERT_TRUE(fit.has_value());
    EXPECT_EQ(fit->linear, cv::Matx22f::zeros());
    EXPECT_NEAR(fit->shift.y, 3.0F, 0.5F);
    // A strong prior shrinks the deformation towards zero, a weak one does not.
    const auto strong = robustRigMotion(f.reference, f.measured, f.weights, origin, 1.0F, 0.05F);
    const auto weak = robustRigMotion(f.reference, f.measured, f.weights, origin, 1.0F, 5.0F);
    ASSERT_TRUE(strong && weak);
    EXPECT_LT(std::abs(strong->linear(1, 1)), 0.01F);
    EXPECT_NEAR(weak->linear(1, 1), 0.03F, 0.003F);
    const std::vector<float> none(f.weights.size(), 0.0F);
    EXPECT_FALSE(robustRigMotion(f.reference, f.measured, none, origin, 1.0F, 3.0F).has_value());
}

}  // namespace
}  // namespace activelight::vision
