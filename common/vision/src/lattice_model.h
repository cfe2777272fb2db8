// Internal to the lattice detector: the calibrated reference model (per-dot
// reference positions, epipolar directions, noise, metric tables), the
// per-column search paths, and the per-frame matcher and motion estimators.
#pragma once

#include "activelight/vision/lattice.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/mat.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace activelight::vision {

// Spot scores of one frame (SpotScorer::score of each pixel), computed on
// demand one row segment at a time (scoreRow: SIMD, bit-identical to the
// scalar score) and kept for the frame: MeanShift, every matching pass and
// the alias check read the same pixels several times. Each row keeps one
// scored interval, grown to cover every request.
class ScorePlane {
public:
    ScorePlane() = default;
    ScorePlane(const cv::Mat& frameBgr, const SpotScorer& scorer) { reset(frameBgr, scorer); }

    // A new frame (CV_8UC3): every score is forgotten, the storage kept.
    void reset(const cv::Mat& frameBgr, const SpotScorer& scorer);

    const cv::Mat& frame() const { return frame_; }
    const SpotScorer& scorer() const { return scorer_; }
    int cols() const { return frame_.cols; }
    int rows() const { return frame_.rows; }

    // Scores every pixel of `box` (clipped to the frame) not scored yet.
    void cover(cv::Rect box);

    // The scores of image row y (0 <= y < rows()), indexed by image x: those
    // for x0 <= x < x1 (clipped to the frame) are valid on return.
    const float* row(int y, int x0, int x1)
    {
        const auto uy = static_cast<size_t>(y);
        if (x0 < lo_[uy] || x1 > hi_[uy]) {
            extend(y, x0, x1);
        }
        return scores_.ptr<float>(y);
    }

    // The scores of image row y without the check: only the pixels of a box
    // passed to cover() (or returned by row()) are valid.
    const float* scoredRow(int y) const { return scores_.ptr<float>(y); }

    // Pixels scored since reset() (for tests and profiling).
    long scoredPixels() const { return scored_; }

private:
    void extend(int y, int x0, int x1);

    cv::Mat frame_;
    SpotScorer scorer_;
    cv::Mat scores_;  // CV_32F, frame size; only the rows' intervals are valid
    std::vector<int> lo_;
    std::vector<int> hi_;
    long scored_ = 0;
};

struct DotModel {
    cv::Point2f ref{0.0F, 0.0F};      // flat-ground position, pixels
    cv::Point2f raised{0.0F, -1.0F};  // unit image direction the dot moves as the surface rises
    float rowSpacing = 1.0F;          // pixels to the neighbouring rows along `raised`
    bool valid = false;               // reliably seen during calibration
    float peak = 1.0F;                // mean calibration peak score
    float detectRate = 0.0F;          // fraction of calibration frames the dot was found in
    float noise = 0.0F;               // height noise during calibration (height units)
    float positionNoise = 0.5F;       // RMS scatter of its calibration positions, pixels
    // Covariance (xx, xy, yy, pixels^2) of those positions (acrossNoise).
    cv::Vec3f positionCov{0.0F, 0.0F, 0.0F};
    // Laser light of the dot's cell (cellLight at its flat-ground position)
    // over the calibration frames: mean and standard deviation.
    float cellMean = 0.0F;
    float cellSpread = 0.0F;
    // Peak strength (as FrameMatch::peak) below which a live match is no
    // measurement of the dot's height: stray peaks of the ground at least
    // this strong lay near the dot on the calibration frames at
    // LatticeSettings::weakMatchRate per frame (strayPeakLevels); 0 = every
    // match is a measurement.
    float strayLevel = 0.0F;
    // Metric mode: shift along `raised` (pixels, ascending) -> height (m) and
    // rover-frame forward distance (m) of the beam point.
    std::vector<float> shiftTable;
    std::vector<float> heightTable;
    std::vector<float> rangeTable;
    size_t groundIndex = 0;           // entry of shiftTable where the search starts: the flat ground's (shift 0)
    float groundX = 0.0F;             // plane-fit coordinates: rover-frame metres, or column index
    float groundY = 0.0F;             // rover-frame metres, or row index
};

// RMS scatter of the dot's calibration positions across its epipolar line
// (perpendicular to `raised`), pixels, at least 0.25 (the floor of
// positionNoise: ten frames of a steady dot say little about its scatter).
inline float acrossNoise(const DotModel& dot)
{
    const float nx = -dot.raised.y;
    const float ny = dot.raised.x;
    const cv::Vec3f& c = dot.positionCov;
    const float variance = nx * nx * c[0] + 2.0F * nx * ny * c[1] + ny * ny * c[2];
    return std::max(0.25F, std::sqrt(std::max(0.0F, variance)));
}

// A column's search path: for every image row the column spans (extended at
// both ends by the largest shift), the x position of the polyline through the
// column's reference dots. The lattice indexing makes columns the more
// vertical direction, so one sample per image row covers the path.
struct ColumnPath {
    std::vector<int> rows;            // dot rows on this path, in image-y order
    std::vector<float> rowT;          // reference y of each of those rows
    std::vector<float> rowGap;        // y distance to the neighbouring rows (mean)
    int yStart = 0;                   // image row of x[0]
    std::vector<float> x;             // path x for image rows yStart, yStart+1, ...
    float xMin = 0.0F;                // smallest and largest of x
    float xMax = 0.0F;
};

// Dots that stand out only in the mean of the calibration frames (each moved
// by its own placement), not in any one frame (road in daylight): no single
// spot can be matched, so the pattern is judged by groups of neighbouring
// dots, their summed contrast against the calibration mean's (section "Road
// daylight" of docs/lattice.md).
// One size of group: `side` x `side` neighbouring dots, and the group
// deficit (summed deviation over the square root of its dots, in spreads)
// that is evidence for it, measured on the calibration frames.
// Judged on light lost (`gained` false: the sum lowest, a negative
// threshold) or on light gained (the highest sum of the deviations, each
// capped at kWeakGainCap spreads, over a positive threshold).
struct WeakGroup {
    int side = 3;
    float threshold = -1.0F;
    bool gained = false;
};

struct WeakPattern {
    std::vector<cv::Point2f> refs;  // the rig's beams at the reference frame's placement
    std::vector<float> meanZ;       // per dot: mean contrast over the calibration frames (robust sigma), NaN = out of view
    std::vector<float> weight;      // per dot: weight of its contrast in the motion search (meanZ, at least 0)
    float spread = 1.0F;            // per-dot spread of that contrast over the frames (median of the dots)
    int groundSize = 5;             // spot contrast ground window, pixels
    int reach = 3;                  // motion search, pixels either way of the calibration pose
    // The group sizes judged (blocks of 3x3 dots and of 6x6), on light lost
    // and on light gained, each with its own threshold.
    std::vector<WeakGroup> groups;
};

struct LatticeModel {
    int rows = 0;
    int cols = 0;
    bool metric = false;
    std::vector<DotModel> dots;
    SpotScorer scorer;
    int halfWindow = 2;
    float bandHalf = 1.5F;            // pixels either side of a column path
    float colSpacing = 4.0F;          // median lateral dot spacing, pixels
    // One lattice step along the rows / columns in the near half of the
    // pattern: a common motion off by one of these matches every dot to its
    // neighbour (an alias), which only the pattern's edges tell apart.
    cv::Point2f colStep{4.0F, 0.0F};
    cv::Point2f rowStep{0.0F, -4.0F};
    std::vector<ColumnPath> columns;
    cv::Rect pathBox;                 // pixels the matching reads at zero motion (paths, bands, centroids)
    cv::Rect patternBox;              // reference pattern bounding box with margin
    cv::Rect nearBox;                 // the same for the near half of the rows (MeanShift)
    cv::Point2f meanShiftRef{0.0F, 0.0F};  // pattern centroid at zero motion
    // Centre of the common motion's linear deformation (RigMotion origin):
    // the centroid of the dots weighted as in the motion fit.
    cv::Point2f deformOrigin{0.0F, 0.0F};
    // The calibration frames showed the pattern deforming (their matches
    // with a deformation fit found clearly more dots than with the
    // translation alone): live frames may try a deformation too
    // (LatticeSettings::deformTrialPx).
    bool deforms = false;
    float maxMotionStep = 6.0F;       // largest MeanShift change per frame, pixels
    cv::Rect phaseBox;                // reference score patch for phase correlation
    cv::Mat phaseRef;                 // CV_32F
    cv::Mat phaseWindow;
    cv::Point2f phaseOffset{0.0F, 0.0F};  // motion of the frame phaseRef came from
    // Fraction of the calibration frames' found dots beyond their height
    // threshold (HazardGrid::outlierRate).
    float outlierRate = 0.0F;
    // How far off its epipolar line a dot's own spot is seen on flat ground:
    // the median acrossNoise of the valid dots, pixels (updateAcrossNoise).
    float acrossNoise = 0.25F;
    // Quantisation step (grey levels) of the calibration frames' 8x8 block
    // means when they are heavily block-coded (blockCodedStep), else 0.
    float blockStep = 0.0F;
    // Set when the dots stand out only in the mean of the calibration frames.
    std::optional<WeakPattern> weak;
    // The rig's pattern was placed on the frames (the spot indexing failed);
    // false when the lattice was indexed from the spots.
    bool rigPlaced = false;
};

struct MatchParams {
    float spotThreshold = 0.3F;   // fraction of the dot's calibration peak
    float maxShiftRows = 4.0F;
    float shiftCost = 0.05F;      // per row spacing of shift
    float skipCost = 1.0F;
    // A match whose displacement differs from the previous matched dot's on
    // the path (or, first in a run, from zero) by more than the calibration
    // scatter costs up to this much (half a skip): relief displaces runs of
    // dots consistently, so a run pays once where it starts, while shifting
    // flat-ground dots onto a stray peak pays at both ends.
    float displacedCost = 0.5F;
    // Also cheap: the displacement of the previous matched dot on the path.
    // Keeps the edge dots of low relief right but lets flat-ground runs slip
    // onto stray peaks more easily, so it is off by default.
    bool followRuns = false;
};

struct FrameMatch {
    std::vector<cv::Point2f> measured;
    std::vector<std::uint8_t> found;
    std::vector<float> peak;
    // Unmatched dots whose stretch of the path is still lit: spots piled up
    // too close to resolve (a wall face), not a missing return.
    std::vector<std::uint8_t> lit;
    // Linear deformation of the common motion this match was made with
    // (about LatticeModel::deformOrigin; zero = a translation).
    cv::Matx22f deform = cv::Matx22f::zeros();
    // The peaks found along every column's path, in path order (image
    // positions and strengths; column c's from columnPeaks[c] to
    // columnPeaks[c + 1]), and whether the match took each.
    std::vector<cv::Point2f> peakCenter;
    std::vector<float> peakStrength;
    std::vector<std::uint8_t> peakTaken;
    std::vector<int> columnPeaks;
};

// Epipolar directions and row spacings from the lattice itself (column
// directions): exact when the laser sits above or below the camera in the
// driving plane, as on the thesis rig.
void estimateEpipolarFromLattice(LatticeModel& model, bool raisedTowardNear);

// LatticeModel::acrossNoise from the valid dots' scatter and their current
// epipolar directions (estimateEpipolarFromLattice and applyRigCalibration
// call it).
void updateAcrossNoise(LatticeModel& model);

// Epipolar directions and metric tables from the rig; dots are matched to
// beams by the offset that best fits the projected flat-ground pattern.
Status applyRigCalibration(LatticeModel& model, const RigCalibration& rig, cv::Size frameSize);

// A lattice indexed from fewer dots than the rig has (weak far rows or edge
// columns) grown to the rig's full pattern: the unseen beams get their
// projected flat-ground positions, shifted like the seen dots, as
// candidate references, so spots just beyond the seen edge have their own
// dots instead of pulling the edge dots. Seen rows or columns that fall
// outside the rig's pattern (stray peaks indexed beside it) are dropped.
// False when nothing changed.
bool extendToRig(LatticeModel& model, const RigCalibration& rig, cv::Size frameSize);

// References checked against the rig's projected flat-ground beams (full
// lattice only, identities already matching the rig): the references minus
// the projections are a smooth field (the rig's mounting error, about an
// affine map), fitted by Cauchy IRLS started from the densest cluster of
// offsets. Dots more than max(3 sigma, 0.4 row spacings) off it were indexed
// onto a neighbouring beam (a block of columns a row off) and take the
// fitted position as candidate reference for the next pass. Returns how
// many moved.
int checkReferencesAgainstRig(LatticeModel& model, const RigCalibration& rig, cv::Size frameSize);

// How many of the references lie on the rig's beams: the valid dots
// (weighted by detection rate) within 0.3 row gaps of their beams'
// projections moved by the mounting's error and the frames' mean pose (a
// translation grown from none over the dots within half a row gap of it,
// so a lattice whole rows off its beams is not counted on them), at the
// identities that fit the rig best. 0 when the lattice does not fit the rig at all.
float referencesOnRig(const LatticeModel& model, const RigCalibration& rig, cv::Size frameSize);

// Each beam's flat-ground point projected into frames of `frameSize` (the
// rig's intrinsics scaled to it), row-major rig.rows x rig.cols; beams
// without a ground point or behind the camera are far off the image.
Expected<std::vector<cv::Point2f>> rigGroundPoints(const RigCalibration& rig, cv::Size frameSize);

// Valid dots a calibration frame showed on average: the valid dots' summed
// detection rates, in dot order.
float expectedDots(const LatticeModel& model);

// Height (metres or row spacings) and forward distance for a shift along `raised`.
float heightFromShift(const DotModel& dot, float shift, bool metric);
float rangeFromShift(const DotModel& dot, float shift);

void buildColumnPaths(LatticeModel& model, float marginPx);
void buildMotionReferences(LatticeModel& model, const cv::Mat& referenceBgr, cv::Point2f referenceMotion);

// Where dot `dot` lies under the common motion: its reference moved by
// `motion` plus `deform` times its offset from the model's deformOrigin.
// (Inline: every matching pass and the height grid evaluate it for each dot.)
inline cv::Point2f expectedPosition(const LatticeModel& model, size_t dot, cv::Point2f motion,
                                    const cv::Matx22f& deform = cv::Matx22f::zeros())
{
    const cv::Point2f ref = model.dots[dot].ref;
    return ref + motion + deform * (ref - model.deformOrigin);
}

// Largest difference between the displacements two deformations give over
// the reference pattern's corners, pixels.
float deformationChange(const LatticeModel& model, const cv::Matx22f& a, const cv::Matx22f& b);

// Weights of the dots in the common-motion fit: far rows meet obstacles
// first, so the near rows carry most of the weight and a large obstacle
// cannot pass itself off as rig motion.
inline float motionFitWeight(const LatticeModel& model, size_t dot)
{
    const int nearRows = std::max(1, (model.rows * 3) / 5);
    return static_cast<int>(dot) / model.cols < nearRows ? 1.0F : 0.25F;
}

// Every dot of the frame matched along its column path (ordered dynamic
// programming, so shifts of several rows keep their identities), the paths
// placed by the common motion (translation `motion`, deformation `deform`).
// The ScorePlane overloads share one frame's scores between calls (the
// plane must hold that frame, scored with model.scorer); the cv::Mat ones
// score what they read for the call alone. With `coarseColumns` n between
// 1 and the model's columns less one, only n columns spread evenly over the
// pattern are matched (coarseColumn), the other columns' dots left unfound
// and without peaks: a cheaper match for a first estimate of the motion.
void matchFrame(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out, const cv::Matx22f& deform = cv::Matx22f::zeros(),
                int coarseColumns = 0);
void matchFrame(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out, const cv::Matx22f& deform = cv::Matx22f::zeros());

// Whether a match of `coarseColumns` n of `cols` columns takes column c:
// columns floor((2i + 1) cols / 2n) for i < n, each in the middle of its
// n-th of the pattern (every column where n is 0 or at least cols).
inline bool coarseColumn(int c, int cols, int coarseColumns)
{
    const int n = coarseColumns;
    if (n <= 0 || n >= cols) {
        return true;
    }
    const int near = c * n / cols;
    for (int i = std::max(0, near - 1); i <= std::min(n - 1, near + 1); ++i) {
        if ((2 * i + 1) * cols / (2 * n) == c) {
            return true;
        }
    }
    return false;
}

// Metric mode, after the frame's final match (`motion` the one the heights
// are taken with; the peaks are the match's): the beams that strike a
// vertical face land at the face's range, so their spots stack along the
// column closer than the ground rows and the ordered match, which prefers
// each dot near its own place, takes every second or third of them (each
// dot a farther beam's spot) and leaves the rest over. Per column, a run of
// at least kFaceBeams consecutive rows is counted onto as many consecutive
// peaks (no peak left out between them) where each peak lies within
// kFaceTolerancePx of where its row's beam meets the face at the range the previous
// peak gave (the rig's range table), starting from a displaced peak; a run
// that explains a peak the match left over replaces the match of its rows
// (rows beyond it matched to its peaks become unmatched, lit). Returns the
// columns changed.
inline constexpr int kFaceBeams = 5;
// How far (pixels, along the line) a peak may lie from where its beam meets
// the face: three times the precision of a spot's three-point fit.
inline constexpr float kFaceTolerancePx = 1.0F;
int matchFaces(const LatticeModel& model, cv::Point2f motion, FrameMatch& match);

// Coarse common motion of the pattern against the reference.
std::optional<cv::Point2f> scoreCentroid(ScorePlane& plane, cv::Rect box);
std::optional<cv::Point2f> scoreCentroid(const cv::Mat& frameBgr, const LatticeModel& model, cv::Rect box);
cv::Point2f meanShiftMotion(ScorePlane& plane, const LatticeModel& model, cv::Point2f start);
cv::Point2f meanShiftMotion(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f start);
cv::Point2f phaseMotion(const cv::Mat& frameBgr, const LatticeModel& model);

// Laser evidence of the whole reference lattice placed at `motion`: per valid
// dot the best score near its predicted position relative to its calibration
// peak, clipped to [-0.5, 1], summed.
float latticeEvidence(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                      const cv::Matx22f& deform = cv::Matx22f::zeros());
float latticeEvidence(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                      const cv::Matx22f& deform = cv::Matx22f::zeros());
// latticeEvidence where it can exceed `bar`, else minus infinity: the
// comparison latticeEvidence(...) > bar, without reading the rest of the
// dots once the ones read decide it.
float latticeEvidenceAbove(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                           const cv::Matx22f& deform, float bar);

// `motion` or the alias one lattice step away (rows and/or columns) that the
// image supports better; `margin` is the evidence gain an alias must show.
cv::Point2f resolveAlias(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion, float margin,
                         const cv::Matx22f& deform = cv::Matx22f::zeros());
cv::Point2f resolveAlias(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion, float margin,
                         const cv::Matx22f& deform = cv::Matx22f::zeros());

}  // namespace activelight::vision
