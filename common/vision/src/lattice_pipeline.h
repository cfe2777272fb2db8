// Internal to the lattice detector: calibration from reference frames and the
// per-frame steps between matching and the Detection.
#pragma once

#include "activelight/base/status.h"
#include "activelight/vision/detection.h"
#include "activelight/vision/lattice_hazard.h"
#include "activelight/vision/rig_calibration.h"
#include "lattice_model.h"
#include "lattice_settings.h"

#include <opencv2/core/mat.hpp>

#include <span>
#include <vector>

namespace activelight::vision {

struct CalibrationInput {
    std::span<const cv::Mat> frames;
    const LatticeSettings& settings;
    const RigCalibration* rig = nullptr;  // optional
};

struct CalibrationResult {
    LatticeModel model;
    // Per calibration frame, per dot: shift along `raised` after motion
    // removal (pixels), NaN where the dot was not found.
    std::vector<std::vector<float>> shifts;
};

// Finds and indexes the lattice in the first frame, then refines every dot's
// reference over all frames and records how reliably and how steadily each
// dot was seen.
Expected<CalibrationResult> calibrateLattice(const CalibrationInput& input);

// Per-dot height noise (plane residuals of the calibration frames, in the
// model's height unit) written into model.dots[].noise.
void assignCalibrationNoise(LatticeModel& model, const std::vector<std::vector<float>>& shifts,
                            const HazardParams& params);

// Matches the frame starting from `motion`, refines the common motion with a
// robust fit when enabled (re-matching once if it moved), resolves lattice
// aliases (whole-step errors of the motion, including a row lost to a large
// pitch jump), returns the motion. `plane` holds the frame (see ScorePlane).
cv::Point2f matchWithMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match);
cv::Point2f matchWithMotion(const cv::Mat& frameBgr, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match);

// Robust refinement of `motion` from the matched dots, re-matching once if it moved.
void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match);

// Heights of the matched dots; dots off their epipolar line count as missing.
HazardGrid heightGrid(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion);

void summarisePose(const FrameMatch& match, PatternPose& pose);

// Regions, side and distance of the hazard dots. The distance comes from
// missing dots and dots at least `heightThreshold` off the plane, not from
// ground dots a step rule marked beside them.
void describeHazard(const LatticeModel& model, const HazardGrid& grid, const HazardResult& result,
                    const FrameMatch& match, float heightThreshold, Detection& out);

}  // namespace activelight::vision
