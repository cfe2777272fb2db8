// The lattice detector (the product's default): every laser dot matched to its
// reference dot, the rig's common motion removed, each dot's shift along its
// epipolar line turned into a height (metric with a rig calibration), and
// Pathfinder-style hazard rules applied to the height grid.
#include "activelight/vision/lattice.h"
#include "activelight/vision/lattice_hazard.h"
#include "activelight/vision/rig_calibration.h"
#include "detectors.h"
#include "lattice_pipeline.h"
#include "lattice_model.h"
#include "lattice_settings.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

namespace activelight::vision {

namespace {

using Clock = std::chrono::steady_clock;

// A frame whose match finds fewer than this fraction of the valid dots a
// calibration frame showed is matched again from the previous motion.
constexpr float kRetryFraction = 0.75F;

// A weak-pattern frame whose group deficit reaches this multiple of its
// threshold alarms at once; weaker evidence must persist one frame (as the
// hazard rules' strong evidence on matched frames).
constexpr float kStrongWeakEvidence = 1.5F;

// Calibration detection rate of a dot calibrationInfo() counts as reliable
// (the pipeline's reliable dots).
constexpr float kReliableDetectRate = 0.9F;

double msSince(Clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

class LatticeDetector final : public Detector {
public:
    LatticeDetector() : descriptors_(latticeDescriptors()), values_(defaultValues(descriptors_))
    {
        settings_ = parseLatticeSettings(values_);
    }

    std::string name() const override { return "lattice"; }
    bool calibrated() const override { return calibrated_; }

    Status calibrate(std::span<const cv::Mat> referenceFrames) override
    {
        CalibrationInput input{referenceFrames, settings_, rig_ ? &*rig_ : nullptr};
        auto result = calibrateLattice(input);
        if (!result) {
            calibrated_ = false;
            return result.status();
        }
        model_ = std::move(result->model);
        calibrationShifts_ = std::move(result->shifts);
        frameSize_ = referenceFrames.front().size();
        updateNoise();
        expectedFound_ = expectedDots(model_);
        calibrated_ = true;
        lastMotion_ = cv::Point2f(0.0F, 0.0F);
        previousEvidence_ = false;
        previous_ = PreviousMatch{};
        strayLevels_ = std::any_of(model_.dots.begin(), model_.dots.end(),
                                   [](const DotModel& dot) { return dot.strayLevel > 0.0F; });
        return Status::ok();
    }

    Detection detect(const cv::Mat& frameBgr) override;

    cv::Mat lastSegmented(int maxWidth = 0) const override;

    std::vector<ParamDescriptor> describeParams() const override { return descriptors_; }
    ParamValues params() const override { return values_; }

    std::vector<ParamError> setParams(const ParamValues& values) override
    {
        auto errors = validateParams(descriptors_, values);
        if (!errors.empty()) {
            return errors;
        }
        for (const auto& [key, value] : values) {
            const auto it = std::find_if(descriptors_.begin(), descriptors_.end(),
                                         [&](const ParamDescriptor& d) { return d.name == key; });
            values_[key] = *validateParam(*it, value);
        }
        settings_ = parseLatticeSettings(values_);
        if (calibrated_) {
            updateNoise();
        }
        return {};
    }

    Status setRigCalibration(const RigCalibration& rig) override
    {
        if (rig.rows < 2 || rig.cols < 2 || rig.beamDirections.size() != static_cast<size_t>(rig.rows * rig.cols)) {
            return Status::error("rig calibration: rows*cols must equal the number of beam_directions (" +
                                 std::to_string(rig.beamDirections.size()) + ")");
        }
        if (calibrated_ && model_.weak) {
            // A weak pattern's references are the previous rig's dot
            // positions placed on the calibration frames' mean, which are not
            // kept: the new rig needs a new calibration.
            calibrated_ = false;
        } else if (calibrated_) {
            LatticeModel updated = model_;
            if (auto status = applyRigCalibration(updated, rig, frameSize_); !status) {
                return status;
            }
            model_ = std::move(updated);
            updateNoise();
        }
        rig_ = rig;
        return Status::ok();
    }

    CalibrationInfo calibrationInfo() const override;

private:
    const HazardParams& hazardParams() const { return model_.metric ? settings_.metric : settings_.uncalibrated; }

    void updateNoise() { assignCalibrationNoise(model_, calibrationShifts_, hazardParams()); }

    cv::Point2f coarseMotion(const cv::Mat& frame)
    {
        if (settings_.method == "meanshift") {
            return meanShiftMotion(plane_, model_, lastMotion_);
        }
        if (settings_.method == "phase") {
            return phaseMotion(frame, model_);
        }
        if (settings_.method == "previous") {
            return lastMotion_;
        }
        return {0.0F, 0.0F};
    }

    void fillDetection(const HazardGrid& grid, const HazardResult& result, Detection& out) const;

    // Per dot, 1 where a found dot's matched peak is no stronger than the
    // ground's stray peaks near it on the calibration frames
    // (DotModel::strayLevel), unless (with
    // LatticeSettings::weakMatchPersistence) the previous frame matched the
    // dot at the same place to within 3x its calibration scatter: a spot
    // stays with the pattern while the ground's texture moves under it (the
    // first frame after calibration, with
    // LatticeSettings::weakFirstFromReference: within 3x of its reference).
    // Such dots are reported as DotState::Weak. Empty where no dot can be.
    const std::vector<std::uint8_t>& weakMatches(cv::Point2f motion, const HazardGrid& grid);

    // Weak matches are no evidence (their `valid` cleared), except, with
    // LatticeSettings::weakSupport, where a found dot that is not weak
    // beside them reads a height on the same side of the ground beyond
    // that fraction of its threshold.
    void leaveOutWeakMatches(const std::vector<std::uint8_t>& weak, HazardGrid& grid) const;

    // A frame of a weak pattern (dots visible only in the mean of the
    // calibration frames): a group of dots whose light has gone is evidence.
    Detection detectWeak(const cv::Mat& frameBgr, Clock::time_point start);

    // Whether motions `a` and `b` differ by at least a quarter of a lattice
    // step along the rows or along the columns.
    bool apartByAQuarterStep(cv::Point2f a, cv::Point2f b) const
    {
        const cv::Point2f d = a - b;
        const auto steps = [&](cv::Point2f step) {
            const float n = step.dot(step);
            return n > 0.0F ? std::abs(d.dot(step)) / n : 0.0F;
        };
        return steps(model_.colStep) >= 0.25F || steps(model_.rowStep) >= 0.25F;
    }

    // Valid dots the match found.
    float foundValid(const FrameMatch& match) const
    {
        int count = 0;
        for (size_t i = 0; i < model_.dots.size(); ++i) {
            count += model_.dots[i].valid && match.found[i] ? 1 : 0;
        }
        return static_cast<float>(count);
    }

    std::vector<ParamDescriptor> descriptors_;
    ParamValues values_;
    LatticeSettings settings_;
    std::optional<RigCalibration> rig_;
    bool calibrated_ = false;
    cv::Size frameSize_;
    LatticeModel model_;
    std::vector<std::vector<float>> calibrationShifts_;  // per calibration frame, per dot (NaN = missing)
    FrameMatch match_;
    FrameMatch retryMatch_;
    // Valid dots a calibration frame showed on average (sum of their detection rates).
    float expectedFound_ = 0.0F;
    ScorePlane plane_;  // the current frame's scores, shared by the stages
    cv::Point2f lastMotion_{0.0F, 0.0F};
    bool previousEvidence_ = false;
    // The previous frame's matched positions, which dots were found, and
    // its motion, for weakMatches (empty after calibration).
    struct PreviousMatch {
        std::vector<cv::Point2f> measured;
        std::vector<std::uint8_t> found;
        cv::Point2f motion{0.0F, 0.0F};
        cv::Matx22f deform = cv::Matx22f::zeros();
    } previous_;
    std::vector<std::uint8_t> weak_;  // weakMatches' answer (empty: none weak)
    bool strayLevels_ = false;        // some dot has a DotModel::strayLevel
    cv::Mat lastPatch_;  // copy of the last frame's pattern region, for lastSegmented()
    cv::Rect lastPatchRect_;
};

Detection LatticeDetector::detect(const cv::Mat& frameBgr)
{
    const auto start = Clock::now();
    Detection out;
    if (!calibrated_ || frameBgr.type() != CV_8UC3 || frameBgr.size() != frameSize_) {
        out.ready = false;
        return out;
    }
    if (model_.weak) {
        return detectWeak(frameBgr, start);
    }
    auto stageStart = Clock::now();
    plane_.reset(frameBgr, model_.scorer);
    cv::Point2f motion = coarseMotion(frameBgr);
    out.stages.push_back({"motion", msSince(stageStart)});

    stageStart = Clock::now();
    motion = matchWithMotion(plane_, model_, settings_, motion, match_, true);
    // A coarse motion off by about half a lattice step (the MeanShift window
    // pulled sideways by reddish ground) leaves most dots between two
    // columns, where neither the refinement nor the alias check recovers
    // them: such a frame is matched again from the previous frame's motion
    // and the match that finds more of the reliably seen dots is kept.
    if (settings_.method != "previous" && foundValid(match_) < kRetryFraction * expectedFound_) {
        const cv::Point2f again = matchWithMotion(plane_, model_, settings_, lastMotion_, retryMatch_, true);
        if (foundValid(retryMatch_) > foundValid(match_)) {
            std::swap(match_, retryMatch_);
            motion = again;
        }
    }
    // A coarse motion off by about half a lattice step laterally can also
    // leave a match that finds most dots: each column path between two
    // columns of spots takes the edge of one or the other within its band
    // (grass at dusk, indoor daylight: 380-390 of 400 found, heights
    // scattered over +-15 cm), the refinement balanced between them and
    // the alias check's whole steps again half a step off. The laser under
    // the predicted dots tells: where the previous frame's motion puts more
    // of it than this one by the alias check's margin, the frame is matched
    // again from there and the placement with more laser kept. Motions
    // within a quarter of a lattice step of each other (along the rows and
    // along the columns) place the dots on the same spots: nothing to check.
    if (settings_.previousCheck && settings_.method != "previous" && settings_.refine &&
        apartByAQuarterStep(motion, lastMotion_)) {
        const float margin = 0.25F * static_cast<float>(std::min(model_.rows, model_.cols));
        const float bar = latticeEvidence(plane_, model_, motion, match_.deform) + margin;
        if (latticeEvidenceAbove(plane_, model_, lastMotion_, match_.deform, bar) > bar) {
            const cv::Point2f again = matchWithMotion(plane_, model_, settings_, lastMotion_, retryMatch_, true);
            if (latticeEvidenceAbove(plane_, model_, again, retryMatch_.deform, bar) > bar) {
                std::swap(match_, retryMatch_);
                motion = again;
            }
        }
    }
    if (settings_.faceMatch) {
        matchFaces(model_, motion, match_);
    }
    lastMotion_ = motion;
    out.stages.push_back({"match", msSince(stageStart)});

    stageStart = Clock::now();
    HazardGrid grid = heightGrid(model_, match_, motion, settings_.besideLineNoEvidence);
    // A heavily block-coded frame (the calibration frames' block-mean
    // quantiser, checked on this frame) is judged by its cells' light.
    const bool blockCoded = model_.blockStep > 0.0F &&
                            blockMeanCoherence(std::span<const cv::Mat>(&frameBgr, 1), model_.patternBox,
                                               model_.blockStep) >= kBlockCoded;
    std::vector<std::uint8_t> changed;
    if (blockCoded) {
        changed = applyCellEvidence(plane_, model_, match_, motion, grid);
    }
    const std::vector<std::uint8_t>& weak = weakMatches(motion, grid);
    if (settings_.weakNoEvidence) {
        leaveOutWeakMatches(weak, grid);
    }
    interpolateMissing(grid, hazardParams().stepThreshold);
    out.stages.push_back({"heights", msSince(stageStart)});

    stageStart = Clock::now();
    HazardResult result = evaluateHazards(grid, hazardParams());
    if (blockCoded && result.obstacle && groundUnchangedCells(changed, result, grid)) {
        result = evaluateHazards(grid, hazardParams());
    }
    // Weak evidence must persist one frame; strong evidence alarms at once, so
    // reaction time is only spent where the evidence is doubtful.
    const bool evidence = result.obstacle;
    if (result.obstacle && !result.strong && settings_.confirmWeak && !previousEvidence_) {
        result.obstacle = false;
    }
    previousEvidence_ = evidence;
    out.pose.shift = motion;
    fillDetection(grid, result, out);
    for (size_t i = 0; i < weak.size(); ++i) {
        if (weak[i] != 0 && out.dots.state[i] == DotState::Found) {
            out.dots.state[i] = DotState::Weak;
        }
    }
    out.stages.push_back({"rules", msSince(stageStart)});

    lastPatchRect_ = (model_.patternBox + cv::Point(cvRound(motion.x), cvRound(motion.y))) &
                     cv::Rect(0, 0, frameBgr.cols, frameBgr.rows);
    frameBgr(lastPatchRect_).copyTo(lastPatch_);
    out.detectMs = msSince(start);
    return out;
}

void LatticeDetector::leaveOutWeakMatches(const std::vector<std::uint8_t>& weak, HazardGrid& grid) const
{
    const size_t n = std::min(weak.size(), grid.valid.size());
    if (settings_.weakSupport <= 0.0F) {
        for (size_t i = 0; i < n; ++i) {
            grid.valid[i] = weak[i] != 0 ? 0 : grid.valid[i];
        }
        return;
    }
    const HazardParams& p = hazardParams();
    // A found dot's deviation beyond the support fraction of its threshold:
    // +1 above the ground, -1 below, 0 within (or no measurement).
    thread_local std::vector<std::int8_t> side;
    side.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
        if (weak[i] != 0 || grid.valid[i] == 0 || grid.state[i] != DotState::Found) {
            continue;
        }
        const float noise = grid.noise.size() > i ? p.noiseFactor * grid.noise[i] : 0.0F;
        const float bar = settings_.weakSupport * std::max(p.heightThreshold, noise);
        const float h = grid.height[i];
        side[i] = static_cast<std::int8_t>(h > bar ? 1 : (h < -bar ? -1 : 0));
    }
    for (size_t i = 0; i < n; ++i) {
        if (weak[i] == 0 || grid.valid[i] == 0) {
            continue;
        }
        const int r = static_cast<int>(i) / grid.cols;
        const int c = static_cast<int>(i) % grid.cols;
        const float h = grid.height[i];
        bool supported = false;
        for (int dr = -1; dr <= 1 && !supported; ++dr) {
            for (int dc = -1; dc <= 1 && !supported; ++dc) {
                const int rr = r + dr;
                const int cc = c + dc;
                if ((dr == 0 && dc == 0) || rr < 0 || rr >= grid.rows || cc < 0 || cc >= grid.cols) {
                    continue;
                }
                const std::int8_t s = side[static_cast<size_t>(rr * grid.cols + cc)];
                supported = (s > 0 && h > 0.0F) || (s < 0 && h < 0.0F);
            }
        }
        if (!supported) {
            grid.valid[i] = 0;
        }
    }
}

Detection LatticeDetector::detectWeak(const cv::Mat& frameBgr, Clock::time_point start)
{
    Detection out;
    const auto stageStart = Clock::now();
    const WeakFrame frame = judgeWeakFrame(frameBgr, model_, settings_.weakLightGained);
    out.stages.push_back({"weak", msSince(stageStart)});
    const size_t n = model_.dots.size();
    DotGrid& dots = out.dots;
    dots.rows = model_.rows;
    dots.cols = model_.cols;
    dots.metric = model_.metric;
    dots.height.assign(n, 0.0F);
    dots.state.assign(n, DotState::Missing);
    dots.hazard.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
        dots.reference.push_back(model_.dots[i].ref);
        dots.measured.push_back(model_.dots[i].ref + frame.motion);
    }
    out.pose.shift = frame.motion;
    // The group's deviation over its threshold (both negative for light
    // lost, both positive for light gained): evidence beyond 1.
    const float ratio = frame.row >= 0 ? frame.deficit / frame.threshold : 0.0F;
    out.obstacle = ratio > 1.0F;
    // As on a matched frame: evidence short of 1.5x its threshold must
    // persist one frame.
    const bool evidence = out.obstacle;
    if (out.obstacle && ratio < kStrongWeakEvidence && settings_.confirmWeak && !previousEvidence_) {
        out.obstacle = false;
    }
    previousEvidence_ = evidence;
    if (out.obstacle) {
        // Light gone from the dots' places: hidden by a raised face or
        // lost in a hole; light gained at them: a face turned to the laser
        // (a raised object's front, or a trench's far wall) brightening its
        // spots. The kind is not told apart at this resolution; the sign of
        // the light is reported.
        out.kind = frame.gained ? ObstacleKind::Positive : ObstacleKind::Negative;
        out.rule = frame.gained ? "light_gained" : "light_lost";
        out.confidence = std::clamp(0.4F + 0.3F * (ratio - 1.0F), 0.0F, 1.0F);
        cv::Rect region;
        for (int r = frame.row; r < frame.row + frame.side; ++r) {
            for (int c = frame.col; c < frame.col + frame.side; ++c) {
                const auto i = static_cast<size_t>(r * model_.cols + c);
                dots.hazard[i] = 1;
                const cv::Point2f p = dots.measured[i];
                const cv::Rect at(cvRound(p.x), cvRound(p.y), 1, 1);
                region = region.area() > 0 ? (region | at) : at;
            }
        }
        out.regions.push_back(cv::Rect2f(region));
    }
    lastPatchRect_ = (model_.patternBox + cv::Point(cvRound(frame.motion.x), cvRound(frame.motion.y))) &
                     cv::Rect(0, 0, frameBgr.cols, frameBgr.rows);
    frameBgr(lastPatchRect_).copyTo(lastPatch_);
    out.detectMs = msSince(start);
    return out;
}

CalibrationInfo LatticeDetector::calibrationInfo() const
{
    CalibrationInfo info;
    if (!calibrated_) {
        info.summary = "not calibrated";
        return info;
    }
    info.patternDots = model_.rows * model_.cols;
    for (const DotModel& dot : model_.dots) {
        info.validDots += dot.valid ? 1 : 0;
        info.reliableDots += dot.valid && !model_.weak && dot.detectRate >= kReliableDetectRate ? 1 : 0;
    }
    const std::string of = " of " + std::to_string(info.patternDots) + " dots";
    if (model_.weak) {
        info.mode = CalibrationMode::WeakPattern;
        std::string sides;
        for (const WeakGroup& group : model_.weak->groups) {
            if (!group.gained) {
                sides += (sides.empty() ? "" : " / ") + std::to_string(group.side) + "x" + std::to_string(group.side);
            }
        }
        const std::string seen = settings_.weakLightGained ? "only light lost or gained" : "only light lost";
        info.summary = "weak pattern: the dots stand out only in the mean of the calibration frames (" +
                       std::to_string(info.validDots) + of + " in view); " + seen + " from blocks of " + sides +
                       " dots is seen: no heights, no distance, no kind, a slower reaction, trenches mostly missed";
        return info;
    }
    const std::string placed = model_.rigPlaced ? "the rig's pattern placed on the frames" : "indexed from the spots";
    const std::string watched = std::to_string(info.validDots) + of + " watched, " + std::to_string(info.reliableDots) +
                                " found in at least 90 % of the calibration frames";
    const std::string measures = model_.metric ? "heights in metres, distance and kind"
                                               : "heights in lattice units (no rig calibration), kind, no distance";
    if (model_.blockStep > 0.0F) {
        info.mode = CalibrationMode::BlockCoded;
        info.summary = "heavily block-coded frames: a lost spot is judged by its 8x8 cell's light, not its height (" +
                       placed + "; " + watched + "); " + measures + " where spots are found";
        return info;
    }
    info.mode = model_.rigPlaced ? CalibrationMode::RigLattice : CalibrationMode::SpotLattice;
    info.summary = "spot lattice matched dot by dot (" + placed + "; " + watched + "): " + measures;
    return info;
}

void LatticeDetector::fillDetection(const HazardGrid& grid, const HazardResult& result, Detection& out) const
{
    const size_t n = model_.dots.size();
    DotGrid& dots = out.dots;
    dots.rows = model_.rows;
    dots.cols = model_.cols;
    dots.metric = model_.metric;
    dots.height = result.residual;
    dots.state = grid.state;
    dots.measured = match_.measured;
    dots.hazard = result.obstacle ? result.hazard : std::vector<std::uint8_t>(n, 0);
    dots.reference.resize(n);
    for (size_t i = 0; i < n; ++i) {
        dots.reference[i] = model_.dots[i].ref;
    }
    summarisePose(match_, out.pose);
    out.obstacle = result.obstacle;
    if (!result.obstacle) {
        return;
    }
    out.kind = result.kind;
    out.rule = result.rule;
    out.confidence = std::clamp(0.4F + 0.3F * result.score, 0.0F, 1.0F);
    describeHazard(model_, grid, result, match_, hazardParams().heightThreshold, settings_.distanceBeyondGround, out);
}

const std::vector<std::uint8_t>& LatticeDetector::weakMatches(cv::Point2f motion, const HazardGrid& grid)
{
    const size_t n = model_.dots.size();
    // No dot with a stray level (dark and most dusk calibrations): no weak
    // match is possible, nothing to remember.
    if (!strayLevels_) {
        weak_.clear();
        return weak_;
    }
    weak_.resize(n);
    const bool previous = settings_.weakMatchPersistence && previous_.found.size() == n;
    // The first frame after calibration has no previous frame; the
    // calibration frames saw each spot at its reference place, so there a
    // dot's offset from its expected position is compared with zero.
    const bool reference = settings_.weakMatchPersistence && settings_.weakFirstFromReference &&
                           previous_.found.empty();
    previous_.found.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const DotModel& dot = model_.dots[i];
        const bool found = grid.state[i] == DotState::Found;
        const bool faint = found && match_.peak[i] <= dot.strayLevel;
        bool stayed = false;
        if (faint && (reference || (previous && previous_.found[i] != 0))) {
            const cv::Point2f now = match_.measured[i] - expectedPosition(model_, i, motion, match_.deform);
            const cv::Point2f before =
                reference ? cv::Point2f(0.0F, 0.0F)
                          : previous_.measured[i] - expectedPosition(model_, i, previous_.motion, previous_.deform);
            stayed = std::hypot(now.x - before.x, now.y - before.y) <= 3.0F * dot.positionNoise;
        }
        weak_[i] = faint && !stayed ? 1 : 0;
        previous_.found[i] = found ? 1 : 0;
    }
    previous_.measured = match_.measured;
    previous_.motion = motion;
    previous_.deform = match_.deform;
    return weak_;
}

cv::Mat LatticeDetector::lastSegmented(int maxWidth) const
{
    if (!calibrated_) {
        return {};
    }
    const int f = reductionFactor(frameSize_.width, maxWidth);
    const cv::Size size(std::max(1, frameSize_.width / f), std::max(1, frameSize_.height / f));
    cv::Mat out(size, CV_8UC1, cv::Scalar(0));
    if (lastPatch_.empty()) {
        return out;
    }
    // Score 0 is the mean background, 1 a mean spot centre: show 0..1.6 as 0..255.
    if (f == 1) {
        cv::Mat region = out(lastPatchRect_);
        scoreImage(lastPatch_, model_.scorer).convertTo(region, CV_8U, 160.0);
        return out;
    }
    // The score is affine in the colour, so the patch's whole blocks are
    // averaged first and scored at the reduced size (f * f fewer pixels);
    // blocks the patch covers only in part stay background.
    const auto blockStart = [f](int v) { return (v + f - 1) / f; };
    const int x0 = blockStart(lastPatchRect_.x);
    const int y0 = blockStart(lastPatchRect_.y);
    const int x1 = std::min(lastPatchRect_.br().x / f, size.width);
    const int y1 = std::min(lastPatchRect_.br().y / f, size.height);
    if (x1 <= x0 || y1 <= y0) {
        return out;
    }
    const cv::Rect blocks(x0 * f - lastPatchRect_.x, y0 * f - lastPatchRect_.y, (x1 - x0) * f, (y1 - y0) * f);
    cv::Mat averaged;
    cv::resize(lastPatch_(blocks), averaged, cv::Size(x1 - x0, y1 - y0), 0.0, 0.0, cv::INTER_AREA);
    cv::Mat region = out(cv::Rect(x0, y0, x1 - x0, y1 - y0));
    scoreImage(averaged, model_.scorer).convertTo(region, CV_8U, 160.0);
    return out;
}

}  // namespace

std::unique_ptr<Detector> createLatticeDetector()
{
    return std::make_unique<LatticeDetector>();
}

}  // namespace activelight::vision
