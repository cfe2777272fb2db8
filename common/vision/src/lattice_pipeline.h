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

#include <optional>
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

// A frame judged on a weak pattern (LatticeModel::weak): the common motion
// that puts the most calibration-weighted contrast under the dots, and the
// group of dots whose summed contrast departed furthest from the
// calibration mean's relative to its group's threshold (in spreads, the
// frame's common deviation taken out): below it (light lost, `deficit` and
// `threshold` negative) or, with `lightGained`, above it (light gained,
// both positive); row/col of its first dot, -1 when no group is in view;
// its side. The group is evidence where deficit / threshold exceeds 1.
struct WeakFrame {
    cv::Point2f motion{0.0F, 0.0F};
    float deficit = 0.0F;
    float threshold = -1.0F;
    int row = -1;
    int col = -1;
    int side = 0;
    bool gained = false;
};
WeakFrame judgeWeakFrame(const cv::Mat& frameBgr, const LatticeModel& model, bool lightGained = true);

// Per-dot height noise (plane residuals of the calibration frames, in the
// model's height unit) written into model.dots[].noise.
void assignCalibrationNoise(LatticeModel& model, const std::vector<std::vector<float>>& shifts,
                            const HazardParams& params);

// The common motion refined (as refineWithMatch) from a match at `motion`
// of LatticeSettings::coarseColumns columns only (matchFrame's
// coarseColumns; that match left in `match`), nullopt where their dots do
// not determine it.
std::optional<RigMotion> coarseColumnMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                                            cv::Point2f motion, FrameMatch& match);

// Matches the frame starting from `motion`, refines the common motion with a
// robust fit when enabled (re-matching once if it moved), resolves lattice
// aliases (whole-step errors of the motion, including a row lost to a large
// pitch jump), returns the motion. With LatticeSettings::coarseColumns and
// the refinement, the first match of every column is made at the motion
// coarseColumnMotion gives where that moves it by more than
// LatticeSettings::coarseRematchPx; where the refinement of that match moves
// it by more than LatticeSettings::coarseTrustPx (> 0), the frame is matched
// as without the few columns (every column at `motion`, re-matches beyond
// kRematchPx). After a move by a lattice step the refinement re-matches
// beyond LatticeSettings::aliasRematchPx (at most rematchPx). `plane` holds
// the frame (see ScorePlane).
// With `recheckAlias` (live frames) a move to an alias is compared once more,
// refined, with the placement it replaced.
cv::Point2f matchWithMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match, bool recheckAlias = false);
cv::Point2f matchWithMotion(const cv::Mat& frameBgr, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match);

// Robust refinement of `motion` from the matched dots, re-matching once if it
// moved by more than LatticeSettings::rematchPx (translation or
// deformation, see deformationChange). The calibration passes re-match
// beyond kRematchPx (the setting's default).
inline constexpr float kRematchPx = 0.75F;
void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match);
// The same with the re-match distance given.
void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match, float rematchPx);

// Matches further off their epipolar line than this many times the
// flat-ground scatter across it (LatticeModel::acrossNoise) are another
// spot than the dot's own (heightGrid).
inline constexpr float kBesideLineSigmas = 3.0F;

// Heights of the matched dots; dots far off their epipolar line (beyond
// max(1.5 px, 0.45 column spacings)) count as missing. With
// `besideLineNoEvidence`, dots matched nearer the line than that but
// beside it by more than kBesideLineSigmas x LatticeModel::acrossNoise,
// and more than half a row spacing along it from their place, are no
// evidence (not valid) and marked in HazardGrid::offLine.
HazardGrid heightGrid(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion,
                      bool besideLineNoEvidence = true);

// Mean score over the dot's cell centred on `p`: a quarter of the column
// spacing to either side, a quarter of the dot's row spacing above and
// below. NaN where the cell leaves the frame.
float cellLight(ScorePlane& plane, const LatticeModel& model, size_t dot, cv::Point2f p);

// Smallest block-mean quantisation step (grey levels) taken as heavy block coding.
inline constexpr float kHeavyBlockStep = 16.0F;

// How well the luma means of the frames' 8x8 blocks (aligned to the image
// origin, inside `box`) sit on the levels 128 + k x `step` grey levels, as
// the means of JPEG blocks whose DC coefficient is quantised with step
// 8 x `step` do: the fraction of the blocks within one grey level of such
// a level (colour blocks whose RGB was clipped drift off it), about
// 2 / step for unquantised means (the step is known: one frame's check).
float blockMeanCoherence(std::span<const cv::Mat> framesBgr, cv::Rect box, float step);

// Coherence from which the block means count as quantised.
inline constexpr float kBlockCoded = 0.4F;

// The largest DC quantisation step (block-mean grey levels, 32 down to
// kHeavyBlockStep) the frames' block means sit on (coherence >=
// kBlockCoded, with two levels holding 5 % of the blocks each: the means
// of a uniform surface sit on some lattice through their one value by
// chance), else 0: a heavily block-coded stream (JPEG quality of about
// 6 or less with the standard tables), where the AC coefficients are
// quantised as coarsely and a dot's position inside its block is no longer
// coded.
float blockCodedStep(std::span<const cv::Mat> framesBgr, cv::Rect box);

// A heavily block-coded frame (see blockCodedStep) codes the light of a
// dot's 8x8 block, not where in the block the dot lies: the match may take
// a column's blocks for spots a row or two off. The coarser evidence that
// survives is the light of each dot's cell against the calibration frames'
// (DotModel::cellMean, cellSpread), where the calibration frames showed the
// cell lit (mean beyond 4 spreads): a cell gone dark (below its mean by 4
// spreads and by half) is a dark missing dot, whatever the match found; a
// missing dot whose cell is not dark is no evidence (its light is there).
// Returns per dot whether its cell's light changed by more than 4 spreads
// either way (relief moves light between cells; a match a row off does not).
std::vector<std::uint8_t> applyCellEvidence(ScorePlane& plane, const LatticeModel& model, const FrameMatch& match,
                                            cv::Point2f motion, HazardGrid& grid);

// On a heavily block-coded frame, found dots whose own cell and the cells
// around them kept their calibration light are taken on the ground (their
// plane residual removed from their height): a displacement the image's
// light does not show is a match a row off. False when nothing changed.
bool groundUnchangedCells(const std::vector<std::uint8_t>& changed, const HazardResult& result, HazardGrid& grid);

void summarisePose(const FrameMatch& match, PatternPose& pose);

// Regions, side and distance of the hazard dots. The distance comes from
// missing dots and dots at least `heightThreshold` off the plane, not from
// ground dots a step rule marked beside them. With `distanceBeyondGround`,
// missing dots from a column's near end row up to a dot found on the ground
// set the distance only where no other hazard dot gives one.
void describeHazard(const LatticeModel& model, const HazardGrid& grid, const HazardResult& result,
                    const FrameMatch& match, float heightThreshold, bool distanceBeyondGround, Detection& out);

}  // namespace activelight::vision
