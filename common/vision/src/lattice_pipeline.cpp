// Per-frame steps of the lattice detector after the coarse motion: robust
// motion refinement, the height grid and the description of a hazard.
#include "lattice_pipeline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace activelight::vision {

namespace {

// Fraction of the calibration frames a dot must have been found in for its
// absence to count as evidence.
constexpr float kReliableRate = 0.9F;

// How far `refined` moves the dots from the motion (translation `motion`,
// deformation `deform`): the larger of its translation's change and its
// deformation's (deformationChange), in pixels.
float motionChange(const LatticeModel& model, const RigMotion& refined, cv::Point2f motion, const cv::Matx22f& deform)
{
    return std::max(std::hypot(refined.shift.x - motion.x, refined.shift.y - motion.y),
                    deformationChange(model, refined.linear, deform));
}

std::optional<RigMotion> refineMotion(const LatticeModel& model, const FrameMatch& match, const LatticeSettings& settings)
{
    thread_local std::vector<cv::Point2f> reference;
    thread_local std::vector<float> weights;
    const size_t n = model.dots.size();
    reference.resize(n);
    weights.resize(n);
    for (size_t i = 0; i < n; ++i) {
        reference[i] = model.dots[i].ref;
        weights[i] = (match.found[i] && model.dots[i].valid) ? motionFitWeight(model, i) : 0.0F;
    }
    return robustRigMotion(reference, match.measured, weights, model.deformOrigin, settings.robustScalePx,
                           settings.deformPx);
}

// Dots found in nearly every calibration frame, and how many of them the
// match found: of one row (row >= 0) or of the whole lattice (row < 0).
struct ReliableCount {
    int reliable = 0;
    int found = 0;
};

// Calls visit(i, dot) for every valid dot of one row (row >= 0) or of the
// whole lattice (row < 0), in dot order.
template <typename Visit>
void forEachValidDot(const LatticeModel& model, int row, const Visit& visit)
{
    const int first = row < 0 ? 0 : row;
    const int last = row < 0 ? model.rows : row + 1;
    for (int r = first; r < last; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            const auto i = static_cast<size_t>(r * model.cols + c);
            const DotModel& dot = model.dots[i];
            if (dot.valid) {
                visit(i, dot);
            }
        }
    }
}

// Reliable dots of one row (row >= 0) or of the whole lattice (row < 0),
// and how many of them `counts(i)` accepts.
template <typename Counts>
ReliableCount countReliable(const LatticeModel& model, int row, const Counts& counts)
{
    ReliableCount count;
    forEachValidDot(model, row, [&](size_t i, const DotModel& dot) {
        if (dot.detectRate >= kReliableRate) {
            ++count.reliable;
            count.found += counts(i) ? 1 : 0;
        }
    });
    return count;
}

// Dot i found within half a row spacing of where the motion puts it along
// its epipolar line (a dot matched further off lies nearer its
// neighbour's spot than its own), at a peak of at least `minStrength` x
// its calibration peak.
bool onOwnSpot(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion, size_t i,
               float minStrength = 0.0F)
{
    const DotModel& dot = model.dots[i];
    if (match.peak[i] < minStrength * dot.peak) {
        return false;
    }
    const float shift = (match.measured[i] - expectedPosition(model, i, motion, match.deform)).dot(dot.raised);
    return std::abs(shift) <= 0.5F * dot.rowSpacing;
}

ReliableCount reliableFound(const LatticeModel& model, const FrameMatch& match, int row)
{
    return countReliable(model, row, [&](size_t i) { return match.found[i] != 0; });
}

// Laser at `p`: the score of its pixel or one of the four beside it reaches `level`.
bool laserAt(ScorePlane& plane, cv::Point2f p, float level)
{
    const int x = cvRound(p.x);
    const int y = cvRound(p.y);
    if (x < 1 || y < 1 || x + 1 >= plane.cols() || y + 1 >= plane.rows()) {
        return false;
    }
    const float* c = plane.row(y, x - 1, x + 2);
    const float v = std::max({c[x - 1], c[x], c[x + 1], plane.row(y - 1, x, x + 1)[x], plane.row(y + 1, x, x + 1)[x]});
    return v >= level;
}

// Reliable dots of one row (row >= 0) or of the whole lattice (row < 0)
// that the match put on their own spots (onOwnSpot).
ReliableCount reliableOnSpot(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion, int row,
                            float minStrength = 0.0F)
{
    return countReliable(model, row, [&](size_t i) {
        return match.found[i] != 0 && onOwnSpot(model, match, motion, i, minStrength);
    });
}

// The valid dots of one row (row >= 0) or of the whole lattice (row < 0),
// each weighted by its calibration detection rate: how many of them a
// flat frame shows (`reliable`, summed rates) and how many of those the
// match put on their spots (`found`). Where a weak laser and sensor noise
// leave few dots found in 90 % of the calibration frames (an end row with
// none), the rates still say how much of the row a frame shows.
struct WeightedCount {
    float reliable = 0.0F;
    float found = 0.0F;
};

WeightedCount weightedOnSpot(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion, int row,
                             bool onSpot, float minStrength = 0.0F)
{
    WeightedCount count;
    forEachValidDot(model, row, [&](size_t i, const DotModel& dot) {
        count.reliable += dot.detectRate;
        if (match.found[i] && (!onSpot || onOwnSpot(model, match, motion, i, minStrength))) {
            count.found += dot.detectRate;
        }
    });
    return count;
}

// After a move by a lattice step: the re-match distance of the refinement at
// the new motion (LatticeSettings::aliasRematchPx, at most rematchPx).
float aliasRematchDistance(const LatticeSettings& settings)
{
    return std::min(settings.rematchPx, settings.aliasRematchPx);
}

// A common motion a whole row off (a pitch jump of about two row spacings
// in one frame at speed, or MeanShift pulled by bright ground below the
// near row) matches every row to its neighbour's spots, which the
// translation fit and the alias check accept (the pattern also stretches,
// so the alias's laser evidence, sampled at its undeformed positions, is no
// better; and one row nearer every dot lies on a brighter spot than its
// own). Its signature: most reliable (>= 90 % calibration detection) dots
// of one end row off their spots - missing, or matched more than half a
// row spacing away (to ground texture beyond the pattern) - and laser one
// row step beyond the other end at most of that row's reliable columns
// (the real row the alias left out; at the far end every valid dot, see
// below). Then the frame is matched again one
// row step over, towards the far side of the lost end, with the motion
// refitted, and that match is kept if it finds at least half an end row
// more reliable dots, or puts that many more on their spots: an alias
// explains the lost row by the unmatched one, where real relief (a hole, a
// drop-off, a face) does not gain a row by shifting. Repeated while a move
// is kept, up to a quarter of the rows (at least twice): a pitch jump of
// 18 px on rows 7 px apart leaves the coarse motion three rows short, and
// each further row needs the same evidence again. Without the laser
// beyond the other end, a far row partly lost in weak light moved a
// matched frame a row off (sand at dusk); an end row lost without it
// leaves the other end row to be checked (a pitch jump stretching the
// pattern displaces the far row as well).
void checkRowAlias(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                   cv::Point2f& motion, FrameMatch& match)
{
    // Live frames: a dot on its spot also at a peak of at least
    // aliasSpotStrength x its calibration peak. Where a motion a row short
    // leaves an end row's predictions on bare ground, the matching still
    // takes texture peaks near half of them (rough ground at dusk: 0.3-0.7
    // of the dots' calibration peaks, where the same row's spots read
    // 0.85-2), so the row did not count as lost, and a move that puts the
    // real row on its spots gained too little over them.
    const float strong = settings.displacedEndRows ? settings.aliasSpotStrength : 0.0F;
    for (int attempt = 0; attempt < std::max(2, model.rows / 4); ++attempt) {
        bool moved = false;
        for (const int row : {0, model.rows - 1}) {
            // With the near row lost (live frames), every valid dot counts,
            // weighted by its detection rate, here and in the gain below:
            // the laser beyond the far end that this branch also needs is
            // something relief does not make (see below), so the faint near
            // row of a weak laser, none of whose dots may be found in 90 %
            // of the calibration frames, can still be taken as lost. The far
            // row lost needs laser beyond the near end, which raised near
            // dots make too: that branch, and the calibration passes, whose
            // rates are still being measured, count the reliable dots.
            const bool weighted = settings.displacedEndRows && row == 0;
            WeightedCount end;
            if (weighted) {
                end = weightedOnSpot(model, match, motion, row, true, strong);
            } else {
                const ReliableCount counted = settings.displacedEndRows
                                                  ? reliableOnSpot(model, match, motion, row, strong)
                                                  : reliableFound(model, match, row);
                end = {static_cast<float>(counted.reliable), static_cast<float>(counted.found)};
            }
            if (end.reliable < 3.0F || 2.0F * (end.reliable - end.found) < end.reliable) {
                continue;
            }
            // Row 0 is nearest the rover: its dots lost means the pattern lies one row farther.
            const cv::Point2f step = row == 0 ? model.rowStep : -model.rowStep;
            // The real row the alias left out lies one row step beyond the other end.
            const int other = row == 0 ? model.rows - 1 : 0;
            const int inner = row == 0 ? model.rows - 2 : 1;
            // Beyond the far end (the near row lost) every valid dot of the
            // far row counts, not only the reliable ones: the far row is the
            // faintest and most tightly packed, and under strong vibration
            // (pitch stretching the pattern in the calibration frames) it is
            // often found in fewer than 90 % of them while its spots are lit
            // in the live frame; requiring reliable dots there left the
            // check without a far row to test. Relief does not put laser
            // beyond the far end where it hides the near row (a face displaces
            // its dots towards the near rows, a drop-off takes them). Beyond
            // the near end raised near-row dots do lie a row nearer, so that
            // test keeps the reliable ones; so do the calibration passes,
            // whose detection rates are still being measured.
            const bool anyValid = settings.displacedEndRows && row == 0;
            int spots = 0;
            int lit = 0;
            for (int c = 0; c < model.cols; ++c) {
                const auto e = static_cast<size_t>(other * model.cols + c);
                const auto n = static_cast<size_t>(inner * model.cols + c);
                const DotModel& dot = model.dots[e];
                if (!dot.valid || (!anyValid && dot.detectRate < kReliableRate)) {
                    continue;
                }
                ++spots;
                const cv::Point2f beyond = expectedPosition(model, e, motion, match.deform) +
                                           (model.dots[e].ref - model.dots[n].ref);
                lit += laserAt(plane, beyond, settings.match.spotThreshold * dot.peak) ? 1 : 0;
            }
            if (spots < 3 || 2 * lit < spots) {
                continue;
            }
            cv::Point2f candidate = motion + step;
            thread_local FrameMatch again;
            matchFrame(plane, model, candidate, settings.match, again, match.deform);
            refineWithMatch(plane, model, settings, candidate, again, aliasRematchDistance(settings));
            const float need = 0.5F * end.reliable;
            const auto found = [&](const FrameMatch& m) {
                return weighted ? weightedOnSpot(model, m, motion, -1, false).found
                                : static_cast<float>(reliableFound(model, m, -1).found);
            };
            const auto onSpot = [&](const FrameMatch& m, cv::Point2f at) {
                return weighted ? weightedOnSpot(model, m, at, -1, true, strong).found
                                : static_cast<float>(reliableOnSpot(model, m, at, -1, strong).found);
            };
            // More on their spots counts only if no reliable dot is lost
            // (a stretched pattern shifted a row puts its far rows on
            // their spots and loses near ones).
            const bool placed = settings.displacedEndRows && found(again) >= found(match) &&
                                onSpot(again, candidate) - onSpot(match, motion) >= need;
            if (found(again) - found(match) >= need || placed) {
                std::swap(match, again);
                motion = candidate;
                moved = true;
            }
            break;
        }
        if (!moved) {
            return;
        }
    }
}

// A strongly vibrating rig does more than translate the pattern: pitch
// changes the row spacing, roll turns the rows, and on a mounting with the
// camera well above the laser, yawed or rolled, with lens distortion, the
// far rows move by several pixels more than the near ones. A translation
// then leaves whole stretches of dots off their spots (missing, or matched
// more than half a row from where it puts them). A linear deformation of
// the common motion is therefore tried when the translation leaves at
// least half a row of the reliable dots off their spots: fitted to the
// translation's matches (near rows weighted as in the translation fit, a
// ridge prior of `deformTrialPx` at the pattern's RMS radius), the frame
// matched again with it, and that match kept only when it puts at least
// half a row more reliable dots on their spots and finds no fewer. Rig
// motion moves every dot by one smooth field, so where it is the cause the
// deformation recovers the lost dots; relief displaces the dots it lies
// under by amounts no linear field follows, and a deformation that only
// trades one stretch of dots for another (the far row pulled between its
// spots to put a raised patch on the ground) gains nothing.
void tryDeformation(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                    cv::Point2f& motion, FrameMatch& match)
{
    // Only where the calibration frames showed the pattern deforming
    // (LatticeModel::deforms); their reference passes fit it throughout.
    if (!model.deforms || settings.deformTrialPx <= 0.0F || settings.deformPx > 0.0F || !settings.refine ||
        !(match.deform == cv::Matx22f::zeros())) {
        return;
    }
    const ReliableCount before = reliableOnSpot(model, match, motion, -1);
    const int need = (model.cols + 1) / 2;
    if (before.reliable - before.found < need) {
        return;
    }
    LatticeSettings deformed = settings;
    deformed.deformPx = settings.deformTrialPx;
    cv::Point2f candidate = motion;
    thread_local FrameMatch trial;
    trial = match;
    refineWithMatch(plane, model, deformed, candidate, trial);
    if (trial.deform == cv::Matx22f::zeros()) {
        return;
    }
    // The refinement may stop with the positions of the match before its
    // last fit: matched once more with the deformation it settled on.
    matchFrame(plane, model, candidate, settings.match, trial, trial.deform);
    const ReliableCount after = reliableOnSpot(model, trial, candidate, -1);
    if (after.found - before.found >= need &&
        reliableFound(model, trial, -1).found >= reliableFound(model, match, -1).found) {
        std::swap(match, trial);
        motion = candidate;
    }
}

// refineWithMatch with the first pass's refinement given (`first`, the fit
// of `match` as it stands; nullopt: fitted here).
void refineFrom(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings, cv::Point2f& motion,
                FrameMatch& match, float rematchPx, std::optional<RigMotion> first)
{
    for (int pass = 0; pass < 2; ++pass) {
        const auto refined = pass == 0 && first ? first : refineMotion(model, match, settings);
        if (!refined) {
            return;
        }
        const float moved = motionChange(model, *refined, motion, match.deform);
        motion = refined->shift;
        if (moved <= rematchPx) {
            match.deform = refined->linear;
            break;
        }
        matchFrame(plane, model, motion, settings.match, match, refined->linear);
    }
}

// The frame's estimate without the first estimate from a few columns: every
// column matched at the coarse motion, re-matched beyond kRematchPx.
LatticeSettings withoutFirstEstimate(const LatticeSettings& settings)
{
    LatticeSettings full = settings;
    full.coarseColumns = 0;
    full.rematchPx = kRematchPx;
    full.aliasRematchPx = kRematchPx;
    return full;
}

}  // namespace

cv::Point2f matchWithMotion(const cv::Mat& frameBgr, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match)
{
    ScorePlane plane(frameBgr, model.scorer);
    return matchWithMotion(plane, model, settings, motion, match);
}

std::optional<RigMotion> coarseColumnMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                                            cv::Point2f motion, FrameMatch& match)
{
    matchFrame(plane, model, motion, settings.match, match, cv::Matx22f::zeros(), settings.coarseColumns);
    return refineMotion(model, match, settings);
}

cv::Point2f matchWithMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match, bool recheckAlias)
{
    if (!settings.refine) {
        matchFrame(plane, model, motion, settings.match, match);
        return motion;
    }
    // The coarse motion is often a few pixels off (MeanShift weighs every
    // laser pixel by its brightness), so a match there mostly serves to
    // refine it, and the frame is matched again where the refinement moved
    // it. A few columns refine it about as well: the first match of every
    // column is then made there. Where they move it by no more than a
    // re-match would need, every column is matched at the coarse motion,
    // as without them.
    cv::Matx22f deform = cv::Matx22f::zeros();
    bool placed = false;
    if (settings.coarseColumns > 0 && settings.coarseColumns < model.cols) {
        const auto coarse = coarseColumnMotion(plane, model, settings, motion, match);
        if (coarse && motionChange(model, *coarse, motion, deform) > settings.coarseRematchPx) {
            matchFrame(plane, model, coarse->shift, settings.match, match, coarse->linear);
            const auto refined = refineMotion(model, match, settings);
            // The few columns can settle a few pixels short where the
            // coarse motion is far off (MeanShift half a column sideways):
            // where the refinement of every column's match moves their
            // motion by more than coarseTrustPx, the frame is estimated as
            // without them, from the coarse motion.
            if (settings.coarseTrustPx > 0.0F && refined &&
                motionChange(model, *refined, coarse->shift, coarse->linear) > settings.coarseTrustPx) {
                return matchWithMotion(plane, model, withoutFirstEstimate(settings), motion, match, recheckAlias);
            }
            motion = coarse->shift;
            refineFrom(plane, model, settings, motion, match, settings.rematchPx, refined);
            placed = true;
        }
    }
    if (!placed) {
        matchFrame(plane, model, motion, settings.match, match, deform);
        refineWithMatch(plane, model, settings, motion, match);
    }
    // A common motion off by a whole lattice step matches every dot to its
    // neighbour and fits as well inside the pattern; only the edges, where
    // one alias sees laser and the other background, tell them apart.
    const float margin = 0.25F * static_cast<float>(std::min(model.rows, model.cols));
    const cv::Point2f resolved = resolveAlias(plane, model, motion, margin, match.deform);
    if (resolved != motion) {
        const cv::Point2f replaced = motion;
        motion = resolved;
        matchFrame(plane, model, motion, settings.match, match, match.deform);
        refineWithMatch(plane, model, settings, motion, match, aliasRematchDistance(settings));
        // The decision was made at a motion that can still be a few pixels
        // off (MeanShift pulled 2.4 px sideways on sand at dusk), where the
        // alias it moved to looked as good as the placement it replaced,
        // both equally misaligned. Refined, the alias is compared once more
        // with that placement, the same step back: where that has clearly
        // more laser, it was the truth.
        if (recheckAlias) {
            const cv::Point2f back = motion - (resolved - replaced);
            const float bar = latticeEvidence(plane, model, motion, match.deform) + margin;
            if (latticeEvidenceAbove(plane, model, back, match.deform, bar) > bar) {
                motion = back;
                matchFrame(plane, model, motion, settings.match, match, match.deform);
                refineWithMatch(plane, model, settings, motion, match, aliasRematchDistance(settings));
            }
        }
    }
    checkRowAlias(plane, model, settings, motion, match);
    tryDeformation(plane, model, settings, motion, match);
    return motion;
}

void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match)
{
    refineWithMatch(plane, model, settings, motion, match, settings.rematchPx);
}

void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match, float rematchPx)
{
    refineFrom(plane, model, settings, motion, match, rematchPx, std::nullopt);
}

HazardGrid heightGrid(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion, bool besideLineNoEvidence)
{
    HazardGrid grid;
    grid.rows = model.rows;
    grid.cols = model.cols;
    const size_t n = model.dots.size();
    grid.height.assign(n, 0.0F);
    grid.state.assign(n, DotState::Missing);
    grid.valid.assign(n, 0);
    grid.u.resize(n);
    grid.v.resize(n);
    grid.noise.resize(n);
    grid.lit = match.lit;
    grid.reliable.resize(n);
    grid.offLine.assign(n, 0);
    grid.outlierRate = model.outlierRate;
    // Dots this far off their epipolar line were matched to the wrong spot.
    const float offLine = std::max(1.5F, 0.45F * model.colSpacing);
    // A spot displaced by relief moves along its epipolar line and stays on
    // it to within the scatter spots show across it on flat ground. A match
    // more than half a row spacing along the line from the dot's place
    // rests its identity on the match alone; when it also lies further
    // beside the line, it is something else the band around the column path
    // caught (ground texture, a stone, a JPEG block) where the dot's own
    // spot was too faint in this frame: no evidence of the dot's beam,
    // neither a height nor a missing dot, but a mismatch of the frame
    // (HazardGrid::offLine). Nearer its place such a match reads ground or
    // small relief either way (spots split by the edges of relief lie there
    // beside their lines too). Section "Other mountings: far-row false
    // alarms" of docs/lattice.md: the clusters read 0.1-1 m below ground at
    // the far rows were mostly peaks one to four rows beyond the pattern's
    // far end and 2-4 px beside the line; spots on a trench floor lie within
    // about 1 px of it.
    const float besideLine = besideLineNoEvidence ? kBesideLineSigmas * model.acrossNoise
                                                  : std::numeric_limits<float>::infinity();
    // A zero deformation's terms are zeros: adding them changes no position.
    const bool deformed = !(match.deform == cv::Matx22f::zeros());
    for (size_t i = 0; i < n; ++i) {
        const DotModel& dot = model.dots[i];
        // A dot the calibration frames missed now and then is not evidence
        // when it is missing (weak spots under bright ambient light flicker
        // below the threshold); found, its height still counts.
        grid.valid[i] = dot.valid && (match.found[i] || dot.detectRate >= kReliableRate) ? 1 : 0;
        grid.u[i] = dot.groundX;
        grid.v[i] = dot.groundY;
        grid.noise[i] = dot.noise;
        grid.reliable[i] = dot.detectRate >= kReliableRate ? 1 : 0;
        if (!match.found[i] || !dot.valid) {
            continue;
        }
        const cv::Point2f expected = deformed ? expectedPosition(model, i, motion, match.deform) : dot.ref + motion;
        const cv::Point2f r = match.measured[i] - expected;
        const float along = r.dot(dot.raised);
        const float across = r.x * -dot.raised.y + r.y * dot.raised.x;
        if (std::abs(across) > offLine) {
            continue;
        }
        if (std::abs(across) > besideLine && std::abs(along) > 0.5F * dot.rowSpacing) {
            grid.valid[i] = 0;
            grid.offLine[i] = 1;
            grid.height[i] = heightFromShift(dot, along, model.metric);
            continue;
        }
        grid.state[i] = DotState::Found;
        grid.height[i] = heightFromShift(dot, along, model.metric);
    }
    return grid;
}

float cellLight(ScorePlane& plane, const LatticeModel& model, size_t dot, cv::Point2f p)
{
    const float hx = std::max(1.0F, 0.25F * model.colSpacing);
    const float hy = std::max(1.0F, 0.25F * model.dots[dot].rowSpacing);
    const int x0 = cvFloor(p.x - hx);
    const int x1 = cvCeil(p.x + hx) + 1;
    const int y0 = cvFloor(p.y - hy);
    const int y1 = cvCeil(p.y + hy) + 1;
    if (x0 < 0 || y0 < 0 || x1 > plane.cols() || y1 > plane.rows()) {
        return std::numeric_limits<float>::quiet_NaN();
    }
    double sum = 0.0;
    for (int y = y0; y < y1; ++y) {
        const float* s = plane.row(y, x0, x1);
        for (int x = x0; x < x1; ++x) {
            sum += s[x];
        }
    }
    return static_cast<float>(sum / static_cast<double>((x1 - x0) * (y1 - y0)));
}

namespace {

// Luma means of the 8x8 blocks inside `box`, in sixteenths of a grey level.
void blockMeans(const cv::Mat& frameBgr, cv::Rect box, std::vector<int>& out)
{
    box &= cv::Rect(0, 0, frameBgr.cols, frameBgr.rows);
    const int bx0 = (box.x + 7) / 8;
    const int by0 = (box.y + 7) / 8;
    const int bx1 = (box.x + box.width) / 8;
    const int by1 = (box.y + box.height) / 8;
    for (int by = by0; by < by1; ++by) {
        for (int bx = bx0; bx < bx1; ++bx) {
            long sum = 0;  // JFIF luma x 1000
            for (int y = 8 * by; y < 8 * by + 8; ++y) {
                const std::uint8_t* p = frameBgr.ptr<std::uint8_t>(y) + 3 * 8 * bx;
                for (int k = 0; k < 8; ++k) {
                    sum += 114 * p[3 * k] + 587 * p[3 * k + 1] + 299 * p[3 * k + 2];
                }
            }
            out.push_back(static_cast<int>((sum * 16 + 32000) / 64000));
        }
    }
}

// Fraction of the blocks whose mean lies within one grey level of 128 plus
// a multiple of `step` (by chance about 2 / step); 0 unless `minLevels` such
// levels hold at least 5 % of the blocks each (when the step is searched:
// the means of a uniform surface sit on some lattice through their one
// value by chance).
float coherenceOf(std::span<const std::pair<int, int>> distinct, double total, float step, int minLevels)
{
    std::vector<std::pair<int, int>> levels;  // level index, blocks on it
    double on = 0.0;
    for (const auto& [m, count] : distinct) {
        const double offset = static_cast<double>(m - 128 * 16) / 16.0;
        const double k = std::round(offset / static_cast<double>(step));
        if (std::abs(offset - k * static_cast<double>(step)) > 1.0) {
            continue;
        }
        on += count;
        const int level = static_cast<int>(k);
        const auto it = std::find_if(levels.begin(), levels.end(), [&](const auto& l) { return l.first == level; });
        if (it == levels.end()) {
            levels.emplace_back(level, count);
        } else {
            it->second += count;
        }
    }
    const auto populated = std::count_if(levels.begin(), levels.end(),
                                         [&](const auto& l) { return static_cast<double>(l.second) >= 0.05 * total; });
    return populated >= minLevels ? static_cast<float>(on / total) : 0.0F;
}

// Distinct block means with their counts: heavily quantised frames have few.
std::vector<std::pair<int, int>> distinctMeans(std::vector<int>& means)
{
    std::sort(means.begin(), means.end());
    std::vector<std::pair<int, int>> distinct;
    for (const int m : means) {
        if (distinct.empty() || distinct.back().first != m) {
            distinct.emplace_back(m, 0);
        }
        ++distinct.back().second;
    }
    return distinct;
}

}  // namespace

float blockMeanCoherence(std::span<const cv::Mat> framesBgr, cv::Rect box, float step)
{
    thread_local std::vector<int> means;
    means.clear();
    for (const cv::Mat& frame : framesBgr) {
        blockMeans(frame, box, means);
    }
    if (means.empty()) {
        return 0.0F;
    }
    const auto distinct = distinctMeans(means);
    return coherenceOf(distinct, static_cast<double>(means.size()), step, 1);
}

float blockCodedStep(std::span<const cv::Mat> framesBgr, cv::Rect box)
{
    std::vector<int> means;
    for (const cv::Mat& frame : framesBgr) {
        blockMeans(frame, box, means);
    }
    // Fewer than about 30 blocks cannot tell a quantiser from chance.
    if (means.size() < 32) {
        return 0.0F;
    }
    const auto distinct = distinctMeans(means);
    const auto total = static_cast<double>(means.size());
    for (int q = 256; q >= static_cast<int>(8.0F * kHeavyBlockStep); --q) {
        const float step = static_cast<float>(q) / 8.0F;
        if (coherenceOf(distinct, total, step, 2) >= kBlockCoded) {
            return step;
        }
    }
    return 0.0F;
}

std::vector<std::uint8_t> applyCellEvidence(ScorePlane& plane, const LatticeModel& model, const FrameMatch& match,
                                            cv::Point2f motion, HazardGrid& grid)
{
    constexpr float kCellSpreads = 4.0F;
    const size_t n = model.dots.size();
    std::vector<std::uint8_t> changed(n, 0);
    grid.blockCoded = true;
    if (grid.lit.size() != n) {
        grid.lit.assign(n, 0);
    }
    for (size_t i = 0; i < n; ++i) {
        const DotModel& dot = model.dots[i];
        const bool shown = std::isfinite(dot.cellSpread) && dot.cellMean > kCellSpreads * dot.cellSpread;
        if (!shown) {
            if (grid.state[i] == DotState::Missing) {
                grid.valid[i] = 0;
            }
            continue;
        }
        const float light = cellLight(plane, model, i, expectedPosition(model, i, motion, match.deform));
        if (!std::isfinite(light)) {
            continue;
        }
        const float margin = kCellSpreads * dot.cellSpread;
        changed[i] = std::abs(light - dot.cellMean) > margin ? 1 : 0;
        if (light < dot.cellMean - margin && light < 0.5F * dot.cellMean) {
            grid.state[i] = DotState::Missing;
            grid.height[i] = 0.0F;
            grid.valid[i] = 1;
            grid.lit[i] = 0;
        } else if (grid.state[i] == DotState::Missing) {
            grid.valid[i] = 0;
        }
    }
    return changed;
}

bool groundUnchangedCells(const std::vector<std::uint8_t>& changed, const HazardResult& result, HazardGrid& grid)
{
    bool moved = false;
    for (int r = 0; r < grid.rows; ++r) {
        for (int c = 0; c < grid.cols; ++c) {
            const auto i = static_cast<size_t>(r * grid.cols + c);
            if (grid.state[i] != DotState::Found || result.residual[i] == 0.0F) {
                continue;
            }
            bool near = false;
            for (int dr = -1; dr <= 1 && !near; ++dr) {
                for (int dc = -1; dc <= 1 && !near; ++dc) {
                    const int rr = r + dr;
                    const int cc = c + dc;
                    near = rr >= 0 && rr < grid.rows && cc >= 0 && cc < grid.cols &&
                           changed[static_cast<size_t>(rr * grid.cols + cc)] != 0;
                }
            }
            if (!near) {
                grid.height[i] -= result.residual[i];
                moved = true;
            }
        }
    }
    return moved;
}

void summarisePose(const FrameMatch& match, PatternPose& pose)
{
    float minX = std::numeric_limits<float>::max();
    float minY = minX;
    float maxX = -minX;
    float maxY = -minX;
    for (size_t i = 0; i < match.measured.size(); ++i) {
        if (match.found[i]) {
            minX = std::min(minX, match.measured[i].x);
            minY = std::min(minY, match.measured[i].y);
            maxX = std::max(maxX, match.measured[i].x);
            maxY = std::max(maxY, match.measured[i].y);
        }
    }
    if (minX > maxX) {
        return;
    }
    pose.center = cv::Point2f(0.5F * (minX + maxX), 0.5F * (minY + maxY));
    pose.size = cv::Size2f(maxX - minX, maxY - minY);
    pose.angleDeg = 0.0F;
}

void describeHazard(const LatticeModel& model, const HazardGrid& grid, const HazardResult& result,
                    const FrameMatch& match, float heightThreshold, bool distanceBeyondGround, Detection& out)
{
    const int rows = model.rows;
    const int cols = model.cols;
    std::vector<int> label(model.dots.size(), -1);
    float columnSum = 0.0F;
    int hazardCount = 0;
    float nearest = std::numeric_limits<float>::max();
    // A run of missing dots from the near end row of a column to a dot
    // found on the ground: no edge the beams fall off (those beyond it would
    // be lost as well) but, at a first flag, a frame whose shift moved the
    // lattice a row onto the nearer spots (a far face outvoting the near
    // row in the alias check: the near row has no spot left). Such dots set
    // the distance only where no other dot of the hazard gives one.
    float nearestBehindGround = nearest;
    const auto groundBeyond = [&](int i) {
        for (int j = i - cols; j >= 0; j -= cols) {
            if (grid.state[static_cast<size_t>(j)] != DotState::Missing) {
                return false;
            }
        }
        for (int j = i + cols; j < rows * cols; j += cols) {
            const auto uj = static_cast<size_t>(j);
            if (grid.state[uj] == DotState::Missing) {
                continue;
            }
            return grid.state[uj] == DotState::Found && !result.hazard[uj] &&
                   std::abs(result.residual[uj]) < heightThreshold;
        }
        return false;
    };
    for (int start = 0; start < rows * cols; ++start) {
        if (!result.hazard[static_cast<size_t>(start)] || label[static_cast<size_t>(start)] >= 0) {
            continue;
        }
        std::vector<int> comp{start};
        label[static_cast<size_t>(start)] = start;
        cv::Point2f lo = match.measured[static_cast<size_t>(start)];
        cv::Point2f hi = lo;
        for (size_t k = 0; k < comp.size(); ++k) {
            const int i = comp[k];
            const auto ui = static_cast<size_t>(i);
            const DotModel& dot = model.dots[ui];
            lo = cv::Point2f(std::min(lo.x, match.measured[ui].x), std::min(lo.y, match.measured[ui].y));
            hi = cv::Point2f(std::max(hi.x, match.measured[ui].x), std::max(hi.y, match.measured[ui].y));
            columnSum += static_cast<float>(i % cols);
            ++hazardCount;
            const bool strong = grid.state[ui] == DotState::Missing || std::abs(result.residual[ui]) >= heightThreshold;
            if (model.metric && strong) {
                float x = 0.0F;
                if (grid.state[ui] == DotState::Missing || result.residual[ui] < 0.0F) {
                    // No return, or a return below the ground (a trench floor or
                    // its far wall): the beam crossed ground level beyond an
                    // edge that lies between this dot and the one nearer the rover.
                    const int r = i / cols;
                    x = r > 0 ? 0.5F * (dot.groundX + model.dots[ui - static_cast<size_t>(cols)].groundX) : dot.groundX;
                } else {
                    const float along =
                        (match.measured[ui] - expectedPosition(model, ui, out.pose.shift, match.deform)).dot(dot.raised);
                    x = rangeFromShift(dot, along);
                }
                if (std::isfinite(x)) {
                    if (distanceBeyondGround && grid.state[ui] == DotState::Missing && groundBeyond(i)) {
                        nearestBehindGround = std::min(nearestBehindGround, x);
                    } else {
                        nearest = std::min(nearest, x);
                    }
                }
            }
            for (int dr = -1; dr <= 1; ++dr) {
                for (int dc = -1; dc <= 1; ++dc) {
                    const int r = i / cols + dr;
                    const int c = i % cols + dc;
                    const int j = r * cols + c;
                    if (r >= 0 && r < rows && c >= 0 && c < cols && result.hazard[static_cast<size_t>(j)] &&
                        label[static_cast<size_t>(j)] < 0) {
                        label[static_cast<size_t>(j)] = start;
                        comp.push_back(j);
                    }
                }
            }
        }
        const float pad = 0.5F * model.colSpacing + 1.0F;
        out.regions.emplace_back(lo.x - pad, lo.y - pad, hi.x - lo.x + 2 * pad, hi.y - lo.y + 2 * pad);
    }
    if (hazardCount > 0) {
        const float meanColumn = columnSum / static_cast<float>(hazardCount);
        out.side = meanColumn < cols / 3.0F ? "left" : (meanColumn > 2.0F * cols / 3.0F ? "right" : "center");
    }
    if (nearest == std::numeric_limits<float>::max()) {
        nearest = nearestBehindGround;
    }
    if (model.metric && nearest < std::numeric_limits<float>::max()) {
        out.distanceM = std::max(0.0F, nearest);
    }
}

}  // namespace activelight::vision
