// Per-frame steps of the lattice detector after the coarse motion: robust
// motion refinement, the height grid and the description of a hazard.
#include "lattice_pipeline.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace activelight::vision {

namespace {

// Fraction of the calibration frames a dot must have been found in for its
// absence to count as evidence.
constexpr float kReliableRate = 0.9F;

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

}  // namespace

cv::Point2f matchWithMotion(const cv::Mat& frameBgr, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match)
{
    ScorePlane plane(frameBgr, model.scorer);
    return matchWithMotion(plane, model, settings, motion, match);
}

cv::Point2f matchWithMotion(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                            cv::Point2f motion, FrameMatch& match)
{
    matchFrame(plane, model, motion, settings.match, match);
    if (!settings.refine) {
        return motion;
    }
    refineWithMatch(plane, model, settings, motion, match);
    // A common motion off by a whole lattice step matches every dot to its
    // neighbour and fits as well inside the pattern; only the edges, where
    // one alias sees laser and the other background, tell them apart.
    const float margin = 0.25F * static_cast<float>(std::min(model.rows, model.cols));
    const cv::Point2f resolved = resolveAlias(plane, model, motion, margin, match.deform);
    if (resolved != motion) {
        motion = resolved;
        matchFrame(plane, model, motion, settings.match, match, match.deform);
        refineWithMatch(plane, model, settings, motion, match);
    }
    return motion;
}

void refineWithMatch(ScorePlane& plane, const LatticeModel& model, const LatticeSettings& settings,
                     cv::Point2f& motion, FrameMatch& match)
{
    for (int pass = 0; pass < 2; ++pass) {
        const auto refined = refineMotion(model, match, settings);
        if (!refined) {
            return;
        }
        const float moved = std::max(std::hypot(refined->shift.x - motion.x, refined->shift.y - motion.y),
                                     deformationChange(model, refined->linear, match.deform));
        motion = refined->shift;
        if (moved <= 0.75F) {
            match.deform = refined->linear;
            break;
        }
        matchFrame(plane, model, motion, settings.match, match, refined->linear);
    }
}

HazardGrid heightGrid(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion)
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
    // Dots this far off their epipolar line were matched to the wrong spot.
    const float offLine = std::max(1.5F, 0.45F * model.colSpacing);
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
        const cv::Point2f r = match.measured[i] - expectedPosition(model, i, motion, match.deform);
        const float along = r.dot(dot.raised);
        const float across = r.x * -dot.raised.y + r.y * dot.raised.x;
        if (std::abs(across) > offLine) {
            continue;
        }
        grid.state[i] = DotState::Found;
        grid.height[i] = heightFromShift(dot, along, model.metric);
    }
    return grid;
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
                    const FrameMatch& match, float heightThreshold, Detection& out)
{
    const int rows = model.rows;
    const int cols = model.cols;
    std::vector<int> label(model.dots.size(), -1);
    float columnSum = 0.0F;
    int hazardCount = 0;
    float nearest = std::numeric_limits<float>::max();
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
                    nearest = std::min(nearest, x);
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
    if (model.metric && nearest < std::numeric_limits<float>::max()) {
        out.distanceM = std::max(0.0F, nearest);
    }
}

}  // namespace activelight::vision
