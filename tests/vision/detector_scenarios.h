// Test helper: the scenarios every thesis detector must pass — a box and a
// trench are flagged, flat ground stays quiet, each with and without vibration.
#pragma once

#include "activelight/vision/detector.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

namespace activelight::vision::testing {

inline std::unique_ptr<Detector> calibratedDetector(const std::string& name,
                                                    const ParamValues& values = {})
{
    auto created = createDetector(name);
    EXPECT_TRUE(created) << created.error();
    if (!created) {
        return nullptr;
    }
    auto detector = std::move(*created);
    const auto errors = detector->setParams(values);
    EXPECT_TRUE(errors.empty()) << (errors.empty() ? "" : errors[0].message);
    const auto frames = calibrationFrames(flat());
    const Status s = detector->calibrate(frames);
    EXPECT_TRUE(s) << s.message();
    EXPECT_TRUE(detector->calibrated());
    return detector;
}

// Vibration offsets used by the "with vibration" cases (pixels).
inline std::vector<cv::Point2f> vibrations()
{
    return {{3.0F, -2.0F}, {-2.5F, 3.5F}, {1.0F, 4.0F}, {-4.0F, -1.5F}};
}

// Runs `scene` (optionally under each vibration) with several noise seeds;
// returns how many frames were flagged, and the kinds seen.
struct Outcome {
    int frames = 0;
    int flagged = 0;
    int positive = 0;
    int negative = 0;
};

inline Outcome run(Detector& d, Scene scene, bool vibrate, int seeds = 4)
{
    Outcome out;
    std::vector<cv::Point2f> offsets{{0.0F, 0.0F}};
    if (vibrate) {
        offsets = vibrations();
    }
    for (const auto& o : offsets) {
        for (int i = 0; i < seeds; ++i) {
            scene.shift = o;
            scene.seed = 77 + static_cast<std::uint64_t>(i);
            const Detection det = d.detect(render(scene));
            EXPECT_TRUE(det.ready);
            ++out.frames;
            if (det.obstacle) {
                ++out.flagged;
                EXPECT_FALSE(det.regions.empty());
                out.positive += det.kind == ObstacleKind::Positive ? 1 : 0;
                out.negative += det.kind == ObstacleKind::Negative ? 1 : 0;
            }
        }
    }
    return out;
}

// The standard expectations, for one detector and parameter set. Every
// frame must be flagged (or quiet); the kind must be right in at least three
// of four flagged frames. checkBoxKind = false for detectors that cannot
// tell a box inside the pattern from missing spots (boundary masking).
inline void expectThesisScenarios(const std::string& name, bool vibrate,
                                  const ParamValues& values = {}, bool checkBoxKind = true)
{
    auto d = calibratedDetector(name, values);
    ASSERT_NE(d, nullptr);
    const Outcome quiet = run(*d, flat(), vibrate);
    EXPECT_EQ(quiet.flagged, 0) << name << ": false alarms on flat ground";
    const Outcome b = run(*d, box(), vibrate);
    EXPECT_EQ(b.flagged, b.frames) << name << ": box missed";
    if (checkBoxKind) {
        EXPECT_GE(4 * b.positive, 3 * b.flagged) << name << ": box not called positive";
    }
    const Outcome t = run(*d, trench(), vibrate);
    EXPECT_EQ(t.flagged, t.frames) << name << ": trench missed";
    EXPECT_GE(4 * t.negative, 3 * t.flagged) << name << ": trench not called negative";
}

}  // namespace activelight::vision::testing
