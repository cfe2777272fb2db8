// Internal: registers the "segment.*" parameters in any detector's table.
#pragma once

#include "activelight/vision/segmentation.h"
#include "param_table.h"

#include <string>
#include <vector>

namespace activelight::vision::detail {

inline constexpr const char* kSegmentationGroup = "Segmentation";

// `seg` maps the owner's Params to its embedded SegmentationParams.
template <typename P, typename Access>
void addSegmentationParams(ParamTable<P>& t, Access seg)
{
    const std::string g = kSegmentationGroup;
    t.add(choice("segment.method", g, "Method", segmenterNames(),
                 "How laser pixels are told from the background"),
          [seg](P& p) -> auto& { return seg(p).method; });
    t.add(flag("segment.threshold.auto", g, "Learn threshold",
               "threshold: learn the red level from the reference frames (Otsu)"),
          [seg](P& p) -> auto& { return seg(p).thresholdAuto; });
    t.add(integer("segment.threshold.level", g, "Red threshold", 0, 255, "",
                  "threshold: red channel level when not learned"),
          [seg](P& p) -> auto& { return seg(p).thresholdLevel; });
    t.add(integer("segment.threshold.margin", g, "Learned margin", -50, 100, "",
                  "threshold: added to the learned level"),
          [seg](P& p) -> auto& { return seg(p).thresholdMargin; });
    t.add(integer("segment.adaptive.block_size", g, "Block size", 3, 99, "px",
                  "adaptive: odd size of the local-mean window"),
          [seg](P& p) -> auto& { return seg(p).adaptiveBlock; });
    t.add(number("segment.adaptive.c", g, "Above local mean", 0.0, 200.0, 1.0, "",
                 "adaptive: grey levels a laser pixel exceeds its local mean by"),
          [seg](P& p) -> auto& { return seg(p).adaptiveC; });
    t.add(number("segment.rgb.u", g, "Red/blue dominance", 1.0, 5.0, 0.05, "",
                 "rgb: red > u * blue"),
          [seg](P& p) -> auto& { return seg(p).rgbU; });
    t.add(number("segment.rgb.v", g, "Red/green dominance", 1.0, 5.0, 0.05, "",
                 "rgb: red > v * green"),
          [seg](P& p) -> auto& { return seg(p).rgbV; });
    t.add(integer("segment.rgb.min_red", g, "Minimum red", 0, 255, "",
                  "rgb: darkest red level that counts"),
          [seg](P& p) -> auto& { return seg(p).rgbMinRed; });
    t.add(integer("segment.hsv.hue_low", g, "Hue low", 0, 179, "",
                  "hsv: start of the laser hue range (OpenCV 0..179); wraps through 0 "
                  "when above hue_high"),
          [seg](P& p) -> auto& { return seg(p).hueLow; });
    t.add(integer("segment.hsv.hue_high", g, "Hue high", 0, 179, "",
                  "hsv: end of the laser hue range"),
          [seg](P& p) -> auto& { return seg(p).hueHigh; });
    t.add(integer("segment.hsv.sat_min", g, "Saturation floor", 0, 255, "",
                  "hsv/backproject: less saturated pixels are not laser colour"),
          [seg](P& p) -> auto& { return seg(p).satMin; });
    t.add(integer("segment.hsv.val_min", g, "Value floor", 0, 255, "",
                  "hsv/backproject: darker pixels are not laser"),
          [seg](P& p) -> auto& { return seg(p).valMin; });
    t.add(integer("segment.backproject.hue_bins", g, "Hue bins", 4, 180, "",
                  "backproject: histogram bins over hue"),
          [seg](P& p) -> auto& { return seg(p).bpHueBins; });
    t.add(integer("segment.backproject.sat_bins", g, "Saturation bins", 1, 64, "",
                  "backproject: histogram bins over saturation"),
          [seg](P& p) -> auto& { return seg(p).bpSatBins; });
    t.add(integer("segment.backproject.threshold", g, "Probability threshold", 1, 255, "",
                  "backproject: laser probability (x255) a pixel needs"),
          [seg](P& p) -> auto& { return seg(p).bpThreshold; });
    t.add(integer("segment.contrast.block", g, "Ambient window", 3, 99, "px",
                  "contrast: odd size of the window in which the ground's own redness is found"),
          [seg](P& p) -> auto& { return seg(p).contrastBlock; });
    t.add(number("segment.contrast.k", g, "Above ambient", 1.0, 20.0, 0.5, "x noise",
                 "contrast: how many times the reference frames' redness noise a laser "
                 "pixel exceeds its local ambient by"),
          [seg](P& p) -> auto& { return seg(p).contrastK; });
    t.add(flag("segment.white.enabled", g, "White cores",
               "count saturated (white) pixels next to laser pixels as laser"),
          [seg](P& p) -> auto& { return seg(p).whiteCores; });
    t.add(integer("segment.white.min_level", g, "White level", 100, 255, "",
                  "brightest channel at least this bright to be a saturated core"),
          [seg](P& p) -> auto& { return seg(p).whiteMin; });
    t.add(integer("segment.white.reach", g, "White reach", 1, 10, "px",
                  "how far from a laser-coloured pixel a white core may extend"),
          [seg](P& p) -> auto& { return seg(p).whiteReach; });
    t.check([seg](const P& p) {
        std::vector<ParamError> errors;
        const auto& s = seg(const_cast<P&>(p));
        if (s.adaptiveBlock % 2 == 0) {
            errors.push_back({"segment.adaptive.block_size",
                              "'segment.adaptive.block_size' must be odd, in [3, 99] px"});
        }
        if (s.contrastBlock % 2 == 0) {
            errors.push_back({"segment.contrast.block",
                              "'segment.contrast.block' must be odd, in [3, 99] px"});
        }
        if (s.hueLow == s.hueHigh) {
            errors.push_back({"segment.hsv.hue_high",
                              "'segment.hsv.hue_high' must differ from 'segment.hsv.hue_low'"});
        }
        return errors;
    });
}

}  // namespace activelight::vision::detail
