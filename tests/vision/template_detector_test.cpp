// Tests of the template-matching detector on synthetic dot-matrix scenes.
#include "detector_scenarios.h"

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

TEST(TemplateDetector, FlagsBoxAndTrenchQuietOnFlat)
{
    expectThesisScenarios("template", false);
}

TEST(TemplateDetector, FlagsBoxAndTrenchQuietOnFlatUnderVibration)
{
    expectThesisScenarios("template", true);
}

TEST(TemplateDetector, EveryMatchMeasureWorks)
{
    for (const char* m : {"sqdiff_normed", "ccorr_normed", "ccoeff_normed"}) {
        SCOPED_TRACE(m);
        auto d = calibratedDetector("template", {{"template.measure", std::string(m)}});
        EXPECT_FALSE(d->detect(render(flat())).obstacle);
        EXPECT_TRUE(d->detect(render(box())).obstacle);
    }
}

TEST(TemplateDetector, LocatesTheDisparity)
{
    auto d = calibratedDetector("template");
    const Detection det = d->detect(render(box()));
    ASSERT_TRUE(det.obstacle);
    ASSERT_FALSE(det.regions.empty());
    // The region overlaps the displaced block.
    const Scene s = box();
    const cv::Rect2f block(dotCentre(s, s.block.row0 - 1, s.block.col0),
                           dotCentre(s, s.block.row1, s.block.col1));
    const cv::Rect2f& r = det.regions[0];
    EXPECT_GT((r & block).area(), 0.0F);
    EXPECT_EQ(det.side, "center");
}

}  // namespace
}  // namespace activelight::vision
