// Hazard rules on the lattice height grid: interpolation of isolated gaps,
// robust ground plane, missing-dot, height, step and max-min rules.
#include "activelight/vision/lattice_hazard.h"

#include "lattice_select.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace activelight::vision {

namespace {

constexpr std::array<std::pair<int, int>, 8> kNeighbours{
    {{-1, -1}, {-1, 0}, {-1, 1}, {0, -1}, {0, 1}, {1, -1}, {1, 0}, {1, 1}}};

bool hasHeight(DotState s)
{
    return s == DotState::Found || s == DotState::Interpolated;
}

// The value nth_element puts in the middle (nthSmallest: the same bits,
// without a branch per comparison); `values` is left as it is.
float medianValue(const std::vector<float>& values)
{
    if (values.empty()) {
        return 0.0F;
    }
    thread_local std::vector<float> scratch;
    return nthSmallest(values, values.size() / 2, scratch);
}

// Weighted least squares of height = a + b*u + c*v on the inliers, seeded by
// the median height of the near half (obstacles enter from the far end).
void fitPlane(const HazardGrid& g, const HazardParams& p, HazardResult& out)
{
    const size_t n = g.height.size();
    // The found valid dots, in dot order: every pass below reads only them.
    thread_local std::vector<size_t> fitted;
    thread_local std::vector<float> near;
    fitted.clear();
    near.clear();
    // Dots before this index lie in the near half of the rows.
    const auto nearEnd = static_cast<size_t>((g.rows + 1) / 2) * static_cast<size_t>(g.cols);
    for (size_t i = 0; i < n; ++i) {
        if (g.valid[i] && g.state[i] == DotState::Found) {
            fitted.push_back(i);
            if (i < nearEnd) {
                near.push_back(g.height[i]);
            }
        }
    }
    if (near.size() < 3) {
        for (const size_t i : fitted) {
            near.push_back(g.height[i]);
        }
    }
    double a = medianValue(near);
    double b = 0.0;
    double c = 0.0;
    if (p.fitPlane) {
        thread_local std::vector<float> absRes;
        thread_local std::vector<double> res;
        absRes.resize(fitted.size());
        res.resize(fitted.size());
        for (int iteration = 0; iteration < 4; ++iteration) {
            // One residual per dot and pass, for both the scale and the gate.
            for (size_t k = 0; k < fitted.size(); ++k) {
                const size_t i = fitted[k];
                res[k] = g.height[i] - (a + b * g.u[i] + c * g.v[i]);
                absRes[k] = static_cast<float>(std::abs(res[k]));
            }
            const float scale = 1.4826F * medianValue(absRes);
            const float gate = std::max(3.0F * scale, 0.5F * p.heightThreshold);
            // The normal equations of (1, u, v), summed element by element
            // (symmetric: six sums), without a 3x3 temporary per dot.
            double suu = 0.0;
            double suv = 0.0;
            double svv = 0.0;
            double su = 0.0;
            double sv = 0.0;
            double s1 = 0.0;
            cv::Vec3d atb(0, 0, 0);
            int used = 0;
            for (size_t k = 0; k < fitted.size(); ++k) {
                if (std::abs(res[k]) > gate) {
                    continue;
                }
                const size_t i = fitted[k];
                const double u = g.u[i];
                const double v = g.v[i];
                const auto h = static_cast<double>(g.height[i]);
                s1 += 1.0;
                su += u;
                sv += v;
                suu += u * u;
                suv += u * v;
                svv += v * v;
                atb[0] += h;
                atb[1] += u * h;
                atb[2] += v * h;
                ++used;
            }
            const cv::Matx33d ata(s1, su, sv, su, suu, suv, sv, suv, svv);
            if (used < 6 || std::abs(cv::determinant(ata)) < 1e-12) {
                break;
            }
            const cv::Vec3d x = ata.inv() * atb;
            // The same plane again gives the same residuals, gate and
            // inliers, i.e. the same plane in every later iteration.
            const bool settled = x[0] == a && x[1] == b && x[2] == c;
            a = x[0];
            b = x[1];
            c = x[2];
            if (settled) {
                break;
            }
        }
    }
    out.planeA = static_cast<float>(a);
    out.planeB = static_cast<float>(b);
    out.planeC = static_cast<float>(c);
    out.residual.assign(n, 0.0F);
    for (size_t i = 0; i < n; ++i) {
        if (hasHeight(g.state[i])) {
            out.residual[i] = static_cast<float>(g.height[i] - (a + b * g.u[i] + c * g.v[i]));
        }
    }
}

float dotThreshold(const HazardGrid& g, const HazardParams& p, float base, size_t i)
{
    const float noise = g.noise.empty() ? 0.0F : g.noise[i];
    return std::max(base, p.noiseFactor * noise);
}

// Connected components (8-connected) of cells where `member` holds.
template <typename Member>
std::vector<std::vector<int>> components(int rows, int cols, const Member& member)
{
    // Not reentrant: `member` must not call components().
    thread_local std::vector<int> label;
    label.assign(static_cast<size_t>(rows * cols), -1);
    std::vector<std::vector<int>> out;
    for (int start = 0; start < rows * cols; ++start) {
        if (!member(start) || label[static_cast<size_t>(start)] >= 0) {
            continue;
        }
        std::vector<int> comp{start};
        label[static_cast<size_t>(start)] = static_cast<int>(out.size());
        for (size_t k = 0; k < comp.size(); ++k) {
            const int r = comp[k] / cols;
            const int c = comp[k] % cols;
            for (const auto& [dr, dc] : kNeighbours) {
                const int rr = r + dr;
                const int cc = c + dc;
                const int j = rr * cols + cc;
                if (rr >= 0 && rr < rows && cc >= 0 && cc < cols && label[static_cast<size_t>(j)] < 0 && member(j)) {
                    label[static_cast<size_t>(j)] = static_cast<int>(out.size());
                    comp.push_back(j);
                }
            }
        }
        out.push_back(std::move(comp));
    }
    return out;
}

// Weak spots flickering in and out of the calibration frames are matched to
// stray light now and then; a finding made of such dots alone is not relief.
bool hasReliableDot(const HazardGrid& g, const std::vector<int>& comp)
{
    return g.reliable.empty() ||
           std::any_of(comp.begin(), comp.end(), [&](int i) { return g.reliable[static_cast<size_t>(i)] != 0; });
}

// Below-ground relief the grid resolves (a trench, a hole, a precipice edge)
// is crossed by neighbouring beams of one row, which all drop: a finding
// made only of dots below the plane needs two of them side by side in a
// row. Dots matched several rows off onto stray light or a JPEG block read
// low too, but scattered: alone, or diagonal neighbours in consecutive rows.
// One or two column paths matched a row off over a stretch read low
// together as well: a groove at most two beams wide running over three or
// more rows along the columns. Relief that wide and that long is a hole a
// wheel rolls over, wider relief drops three neighbouring beams of a row,
// and a narrow hole drops a short run, so such a stripe needs three dots
// side by side in some row.
bool belowGroundIsResolved(const HazardGrid& g, const std::vector<float>& residual, const std::vector<int>& comp)
{
    if (std::any_of(comp.begin(), comp.end(), [&](int i) { return residual[static_cast<size_t>(i)] >= 0.0F; })) {
        return true;
    }
    std::vector<std::uint8_t> member(static_cast<size_t>(g.rows * g.cols), 0);
    int minRow = g.rows;
    int maxRow = -1;
    for (int i : comp) {
        member[static_cast<size_t>(i)] = 1;
        minRow = std::min(minRow, i / g.cols);
        maxRow = std::max(maxRow, i / g.cols);
    }
    // Dots i, i+1, ..., i+length-1 of one row all in the finding.
    const auto sideBySide = [&](int i, int length) {
        for (int k = 1; k < length; ++k) {
            if (i % g.cols + k >= g.cols || member[static_cast<size_t>(i + k)] == 0) {
                return false;
            }
        }
        return true;
    };
    const int needed = maxRow - minRow + 1 >= 3 ? 3 : 2;
    return std::any_of(comp.begin(), comp.end(), [&](int i) { return sideBySide(i, needed); });
}

// Relief displaces neighbouring beams together: an obstacle raises the dots
// of neighbouring columns, a hole or drop-off lowers them. A column path
// slid a row or two onto stray peaks (ground texture, tile edges, JPEG
// blocks) reads high or low along that column alone, and a neighbouring
// column that slid beside it slid on its own, as likely the other way. A
// finding is relief only if two of its dots in neighbouring columns (8-
// connected) lie on the same side of the plane; one confined to one column,
// or whose columns disagree, is columns matched off.
bool spansColumnsTogether(const HazardGrid& g, const std::vector<float>& residual, const std::vector<int>& comp,
                          bool sameSide)
{
    std::vector<std::int8_t> side(static_cast<size_t>(g.rows * g.cols), 0);
    for (int i : comp) {
        side[static_cast<size_t>(i)] = residual[static_cast<size_t>(i)] >= 0.0F ? 1 : -1;
    }
    for (int i : comp) {
        const int r = i / g.cols;
        const int c = i % g.cols;
        if (c + 1 >= g.cols) {
            continue;
        }
        for (int dr = -1; dr <= 1; ++dr) {
            const int rr = r + dr;
            if (rr < 0 || rr >= g.rows) {
                continue;
            }
            const std::int8_t other = side[static_cast<size_t>(rr * g.cols + c + 1)];
            if (other != 0 && (!sameSide || other == side[static_cast<size_t>(i)])) {
                return true;
            }
        }
    }
    return false;
}

// A finding is relief when its dots above the plane are (two of them in
// neighbouring columns), or when its dots below the plane are, resolved as
// below-ground relief (belowGroundIsResolved) on their own. A raised dot
// beside a stripe of lowered ones does not make the stripe relief: column
// paths slid a row or two over a stretch leave dots of both signs (indoor
// daylight: two columns 20 cm low over four rows, two dots of one of them
// 13 cm high just nearer).
bool isRelief(const HazardGrid& g, const std::vector<float>& residual, const std::vector<int>& comp, bool acrossColumns)
{
    if (!acrossColumns) {
        return spansColumnsTogether(g, residual, comp, false) && belowGroundIsResolved(g, residual, comp);
    }
    std::vector<int> above;
    std::vector<int> below;
    for (int i : comp) {
        (residual[static_cast<size_t>(i)] >= 0.0F ? above : below).push_back(i);
    }
    return (above.size() >= 2 && spansColumnsTogether(g, residual, above, true)) ||
           (below.size() >= 2 && spansColumnsTogether(g, residual, below, true) && belowGroundIsResolved(g, residual, below));
}

// What the height, step and max-min rules read of one frame's grid, once:
// which dots are found and valid, each dot's height threshold
// (dotThreshold), and the found valid dots and those of them beyond their
// height threshold (the frame's own outliers).
struct FrameOutliers {
    int found = 0;
    int outliers = 0;
    std::vector<std::uint8_t> outlier;
    std::vector<std::uint8_t> foundValid;
    std::vector<float> heightThreshold;
    // Of the dots matched beside their line (HazardGrid::offLine), those
    // whose height would lie beyond their threshold; 0 when there are none.
    int besideOutliers = 0;
    std::vector<std::uint8_t> besideOutlier;
};

void frameOutliers(const HazardGrid& g, const HazardParams& p, const HazardResult& plane, FrameOutliers& f)
{
    const size_t n = g.state.size();
    const std::vector<float>& residual = plane.residual;
    f.found = 0;
    f.outliers = 0;
    f.besideOutliers = 0;
    f.outlier.assign(n, 0);
    f.besideOutlier.assign(n, 0);
    f.foundValid.resize(n);
    f.heightThreshold.resize(n);
    const bool beside = g.offLine.size() == n;
    for (size_t i = 0; i < n; ++i) {
        f.heightThreshold[i] = dotThreshold(g, p, p.heightThreshold, i);
        f.foundValid[i] = g.valid[i] && g.state[i] == DotState::Found ? 1 : 0;
        if (beside && g.offLine[i] != 0) {
            // Matched beside its line: a found dot of the frame, an outlier
            // where its height (not evidence) is beyond its threshold.
            ++f.found;
            const float r = g.height[i] - (plane.planeA + plane.planeB * g.u[i] + plane.planeC * g.v[i]);
            if (std::abs(r) > f.heightThreshold[i]) {
                f.besideOutlier[i] = 1;
                ++f.besideOutliers;
                ++f.outliers;
            }
            continue;
        }
        if (!f.foundValid[i]) {
            continue;
        }
        ++f.found;
        if (std::abs(residual[i]) > f.heightThreshold[i]) {
            f.outlier[i] = 1;
            ++f.outliers;
        }
    }
}

// Connected dots finding `comp` needs: min_hazard_dots, more where flat
// ground shows many outliers (chanceClusterSize). The outlier rate is the
// larger of the calibration frames' and this frame's own outside the
// finding: a live frame can be noisier than the ten calibration frames
// (weaker contrast, more stray light), and its other dots tell by how much.
// The finding's own dots are left out, so relief does not raise its own bar,
// and so are the dots matched beside their line in and next to it (spots on
// relief are split by its edges and smeared on its faces). A step finding
// is also weighed against the frame's own steps (`frameSteps`: found valid
// dots a step beyond their threshold above or below a neighbour, the
// finding's included; HazardParams::stepOutlierRate): on rough ground the
// far rows' dots are matched a fraction of a row off here and there, each
// within the height threshold, and neighbouring dots read a step apart all
// over those rows without any dot beyond its height threshold.
int supportNeeded(const HazardGrid& g, const HazardParams& p, const FrameOutliers& frame, const std::vector<int>& comp,
                  int frameSteps = 0)
{
    float rate = g.outlierRate;
    if (p.frameOutlierRate && p.stepOutlierRate && frameSteps > 0 && frame.found > 0) {
        // Every dot of a step finding is one of the frame's steps.
        const int outside = frameSteps - static_cast<int>(comp.size());
        rate = std::max(rate, static_cast<float>(outside) / static_cast<float>(frame.found));
    }
    if (p.frameOutlierRate && frame.found > 0) {
        int own = 0;
        for (int i : comp) {
            own += frame.outlier[static_cast<size_t>(i)];
        }
        if (frame.besideOutliers > 0) {
            thread_local std::vector<std::uint8_t> beside;
            beside.assign(g.offLine.size(), 0);
            for (int i : comp) {
                const int r = i / g.cols;
                const int c = i % g.cols;
                for (int rr = std::max(0, r - 1); rr <= std::min(g.rows - 1, r + 1); ++rr) {
                    for (int cc = std::max(0, c - 1); cc <= std::min(g.cols - 1, c + 1); ++cc) {
                        const auto j = static_cast<size_t>(rr * g.cols + cc);
                        own += frame.besideOutlier[j] != 0 && beside[j] == 0 ? 1 : 0;
                        beside[j] = 1;
                    }
                }
            }
        }
        rate = std::max(rate, static_cast<float>(frame.outliers - own) / static_cast<float>(frame.found));
    }
    if (rate <= 0.0F) {
        return p.minHazardDots;
    }
    return chanceClusterSize(rate, frame.found, p.minHazardDots);
}

struct Evidence {
    float positive = 0.0F;
    float negative = 0.0F;
};

void fire(HazardResult& out, const char* rule, float score)
{
    if (!out.obstacle) {
        out.rule = rule;
    }
    out.obstacle = true;
    out.score = std::max(out.score, score);
}

// At least two of the component's rows hold two or more of its dots. On a
// heavily block-coded frame a column of blocks losing its coefficients
// darkens a stripe of cells along one beam column, now and then with a cell
// of the next column beside it; the shadow of relief, a trench or a
// drop-off darkens neighbouring beams over more than one row.
bool twoBeamsWideInTwoRows(const HazardGrid& g, const std::vector<int>& comp)
{
    std::vector<int> perRow(static_cast<size_t>(g.rows), 0);
    for (int i : comp) {
        ++perRow[static_cast<size_t>(i / g.cols)];
    }
    return std::count_if(perRow.begin(), perRow.end(), [](int k) { return k >= 2; }) >= 2;
}

void missingRules(const HazardGrid& g, const HazardParams& p, HazardResult& out, Evidence& ev)
{
    auto missing = [&](int i) {
        return g.valid[static_cast<size_t>(i)] && g.state[static_cast<size_t>(i)] == DotState::Missing;
    };
    auto lit = [&](int i) { return !g.lit.empty() && g.lit[static_cast<size_t>(i)] != 0; };
    for (int r = 0; r < std::min(p.nearRows, g.rows); ++r) {
        int run = 0;
        for (int c = 0; c < g.cols; ++c) {
            run = (missing(r * g.cols + c) && !lit(r * g.cols + c)) ? run + 1 : 0;
            if (run >= p.minMissingNear) {
                for (int k = c - run + 1; k <= c; ++k) {
                    out.hazard[static_cast<size_t>(r * g.cols + k)] = 1;
                }
                fire(out, "missing_near", static_cast<float>(run) / static_cast<float>(p.minMissingNear));
                ev.negative += static_cast<float>(run);
            }
        }
    }
    for (const auto& comp : components(g.rows, g.cols, missing)) {
        int litCount = 0;
        int minRow = g.rows;
        int maxRow = -1;
        for (int i : comp) {
            litCount += lit(i) ? 1 : 0;
            minRow = std::min(minRow, i / g.cols);
            maxRow = std::max(maxRow, i / g.cols);
        }
        if (g.blockCoded && !twoBeamsWideInTwoRows(g, comp)) {
            continue;
        }
        const int size = static_cast<int>(comp.size());
        const bool piledUp = 2 * litCount >= size;
        const int needed = piledUp ? 2 * p.minMissingCluster : p.minMissingCluster;
        if (size < needed || (piledUp && maxRow == minRow)) {
            continue;
        }
        for (int i : comp) {
            out.hazard[static_cast<size_t>(i)] = 1;
        }
        fire(out, "missing_cluster", static_cast<float>(size) / static_cast<float>(needed));
        (piledUp ? ev.positive : ev.negative) += static_cast<float>(size);
    }
}

void heightAndStepRules(const HazardGrid& g, const HazardParams& p, const FrameOutliers& frame, HazardResult& out,
                        Evidence& ev)
{
    const size_t n = g.height.size();
    thread_local std::vector<float> ratio;
    thread_local std::vector<float> stepRatio;
    // Each dot's step threshold, once.
    thread_local std::vector<float> stepThreshold;
    ratio.assign(n, 0.0F);
    stepRatio.assign(n, 0.0F);
    stepThreshold.resize(n);
    const std::vector<float>& res = out.residual;
    for (size_t i = 0; i < n; ++i) {
        if (g.valid[i] && hasHeight(g.state[i])) {
            ratio[i] = std::abs(res[i]) / frame.heightThreshold[i];
        }
        stepThreshold[i] = dotThreshold(g, p, p.stepThreshold, i);
    }
    // Step: a neighbour pair differing by more than the step threshold marks
    // the dot farther from the plane (both where they are equally far).
    const auto step = [&](size_t i, size_t j) {
        const float thr = std::max(stepThreshold[i], stepThreshold[j]);
        const float s = std::abs(res[i] - res[j]) / thr;
        const float ai = std::abs(res[i]);
        const float aj = std::abs(res[j]);
        // Which dot is farther is as good as random to a branch predictor:
        // both are written, each with its own value where it is not marked.
        const float toI = std::max(stepRatio[i], s);
        stepRatio[i] = ai >= aj ? toI : stepRatio[i];
        const float toJ = std::max(stepRatio[j], s);
        stepRatio[j] = aj >= ai ? toJ : stepRatio[j];
    };
    // Each pair once, between found valid dots: the neighbour to the right,
    // then the three in the next row (left, below, right).
    const std::vector<std::uint8_t>& fv = frame.foundValid;
    const auto cols = static_cast<size_t>(g.cols);
    for (int r = 0; r < g.rows; ++r) {
        const bool below = r + 1 < g.rows;
        for (int c = 0; c < g.cols; ++c) {
            const auto i = static_cast<size_t>(r * g.cols + c);
            if (!fv[i]) {
                continue;
            }
            const bool right = c + 1 < g.cols;
            if (right && fv[i + 1]) {
                step(i, i + 1);
            }
            if (below) {
                const size_t j = i + cols;
                if (c > 0 && fv[j - 1]) {
                    step(i, j - 1);
                }
                if (fv[j]) {
                    step(i, j);
                }
                if (right && fv[j + 1]) {
                    step(i, j + 1);
                }
            }
        }
    }
    auto apply = [&](const std::vector<float>& rs, const char* rule, bool steps) {
        // The frame's own steps (supportNeeded): found valid dots marked by
        // a step, counted once there is a finding to weigh.
        int frameSteps = -1;
        for (const auto& comp : components(g.rows, g.cols, [&](int i) { return rs[static_cast<size_t>(i)] > 1.0F; })) {
            if (steps && frameSteps < 0) {
                frameSteps = 0;
                for (size_t i = 0; i < n; ++i) {
                    frameSteps += fv[i] != 0 && rs[i] > 1.0F ? 1 : 0;
                }
            }
            const int needed = supportNeeded(g, p, frame, comp, std::max(0, frameSteps));
            // A run confined to one column (or columns displaced opposite
            // ways) is the signature of columns matched a row off (stray
            // light, JPEG blocks), not of an obstacle, which displaces
            // neighbouring beams together.
            if (static_cast<int>(comp.size()) < needed ||
                (p.minHazardDots > 1 && !isRelief(g, out.residual, comp, p.reliefAcrossColumns)) ||
                !hasReliableDot(g, comp)) {
                continue;
            }
            float best = 0.0F;
            for (int i : comp) {
                const auto k = static_cast<size_t>(i);
                out.hazard[k] = 1;
                best = std::max(best, rs[k]);
                (out.residual[k] >= 0.0F ? ev.positive : ev.negative) += rs[k];
            }
            fire(out, rule, best);
            if (best >= 1.5F || static_cast<int>(comp.size()) >= needed + 1) {
                out.strong = true;
            }
        }
    };
    apply(ratio, "height", false);
    apply(stepRatio, "step", true);
}

// The trim-th smallest and largest of `values` (the values a full sort puts
// at those places; needs values.size() >= 2 * trim + 2). Reorders `values`
// only where it holds a NaN or trim is large: then by nth_element.
std::pair<float, float> trimmedExtremes(std::vector<float>& values, size_t trim)
{
    constexpr size_t kScanned = 8;
    if (trim < kScanned) {
        // The trim + 1 smallest and largest so far, each sorted from the extreme inwards.
        std::array<float, kScanned> low{};
        std::array<float, kScanned> high{};
        size_t kept = 0;
        bool ordered = true;
        for (const float v : values) {
            if (std::isnan(v)) {
                ordered = false;
                break;
            }
            if (kept <= trim) {
                size_t k = kept;
                for (; k > 0 && v < low[k - 1]; --k) {
                    low[k] = low[k - 1];
                }
                low[k] = v;
                k = kept;
                for (; k > 0 && v > high[k - 1]; --k) {
                    high[k] = high[k - 1];
                }
                high[k] = v;
                ++kept;
                continue;
            }
            if (v < low[trim]) {
                size_t k = trim;
                for (; k > 0 && v < low[k - 1]; --k) {
                    low[k] = low[k - 1];
                }
                low[k] = v;
            }
            if (v > high[trim]) {
                size_t k = trim;
                for (; k > 0 && v > high[k - 1]; --k) {
                    high[k] = high[k - 1];
                }
                high[k] = v;
            }
        }
        if (ordered) {
            return {low[trim], high[trim]};
        }
    }
    const auto loAt = values.begin() + static_cast<long>(trim);
    const auto hiAt = values.end() - 1 - static_cast<long>(trim);
    std::nth_element(values.begin(), loAt, values.end());
    const float lo = *loAt;
    std::nth_element(loAt + 1, hiAt, values.end());
    return {lo, *hiAt};
}

void rangeRule(const HazardGrid& g, const HazardParams& p, const FrameOutliers& frame, HazardResult& out, Evidence& ev)
{
    thread_local std::vector<float> res;
    res.clear();
    for (size_t i = 0; i < g.height.size(); ++i) {
        if (frame.foundValid[i]) {
            res.push_back(out.residual[i]);
        }
    }
    const auto trim = static_cast<size_t>(std::max(0, p.minHazardDots - 1));
    if (res.size() < 2 * trim + 2) {
        return;
    }
    const auto [lo, hi] = trimmedExtremes(res, trim);
    const float spread = hi - lo;
    // The threshold below is at least range_threshold.
    if (spread <= p.rangeThreshold) {
        return;
    }
    // Pure measurement noise spreads the trimmed heights of a few hundred dots
    // over about six sigma; the rule is only meaningful beyond that, so its
    // threshold is at least twice noise_factor times the typical dot noise.
    thread_local std::vector<float> noise;
    noise.clear();
    for (size_t i = 0; i < g.noise.size(); ++i) {
        if (frame.foundValid[i]) {
            noise.push_back(g.noise[i]);
        }
    }
    const float threshold = std::max(p.rangeThreshold, 2.0F * p.noiseFactor * medianValue(noise));
    if (spread <= threshold) {
        return;
    }
    // The obstacle is whatever stands out from the plane, not the plane itself,
    // and like any relief it is spatially coherent: connected dots over more
    // than one column. Isolated outliers scattered over the grid (weak spots
    // matched to a JPEG block edge or the neighbouring row) spread the
    // trimmed heights as well, but are no obstacle.
    auto outlier = [&](int i) {
        const auto k = static_cast<size_t>(i);
        return g.valid[k] && g.state[k] == DotState::Found &&
               std::abs(out.residual[k]) >= dotThreshold(g, p, 0.5F * threshold, k);
    };
    std::vector<int> marked;
    for (const auto& comp : components(g.rows, g.cols, outlier)) {
        if (static_cast<int>(comp.size()) >= supportNeeded(g, p, frame, comp) &&
            (p.minHazardDots <= 1 || isRelief(g, out.residual, comp, p.reliefAcrossColumns)) &&
            hasReliableDot(g, comp)) {
            marked.insert(marked.end(), comp.begin(), comp.end());
        }
    }
    if (marked.empty()) {
        return;
    }
    for (int i : marked) {
        out.hazard[static_cast<size_t>(i)] = 1;
    }
    (std::abs(hi) >= std::abs(lo) ? ev.positive : ev.negative) += spread / threshold;
    fire(out, "range", spread / threshold);
}

}  // namespace

int chanceClusterSize(float outlierRate, int dots, int minDots)
{
    // Fixed 8-connected polyominoes (polyplets) of k cells: shapes per anchor cell.
    constexpr std::array<double, 9> kShapes{1.0, 1.0, 4.0, 20.0, 110.0, 638.0, 3832.0, 23592.0, 147941.0};
    constexpr double kChance = 0.01;
    const double p = std::clamp(static_cast<double>(outlierRate), 0.0, 1.0);
    int k = std::max(1, minDots);
    while (k + 1 < static_cast<int>(kShapes.size()) &&
           static_cast<double>(dots) * kShapes[static_cast<size_t>(k)] * std::pow(p, k) > kChance) {
        ++k;
    }
    return k;
}

void interpolateMissing(HazardGrid& g, float consistency)
{
    // Only valid missing dots are estimated (both passes below visit them in
    // dot order).
    thread_local std::vector<int> missing;
    missing.clear();
    const size_t n = std::min({g.state.size(), g.valid.size(), static_cast<size_t>(std::max(0, g.rows * g.cols))});
    for (size_t i = 0; i < n; ++i) {
        if (g.state[i] == DotState::Missing && g.valid[i]) {
            missing.push_back(static_cast<int>(i));
        }
    }
    if (missing.empty()) {
        return;
    }
    thread_local std::vector<DotState> before;
    before.assign(g.state.begin(), g.state.end());
    auto known = [&](int r, int c) {
        if (r < 0 || r >= g.rows || c < 0 || c >= g.cols) {
            return false;
        }
        return before[static_cast<size_t>(r * g.cols + c)] == DotState::Found;
    };
    auto gap = [&](int r, int c) {
        return r >= 0 && r < g.rows && c >= 0 && c < g.cols &&
               g.valid[static_cast<size_t>(r * g.cols + c)] &&
               before[static_cast<size_t>(r * g.cols + c)] == DotState::Missing;
    };
    for (const int m : missing) {
        const int r = m / g.cols;
        const int c = m % g.cols;
        const auto i = static_cast<size_t>(m);
        const bool opposite = (known(r, c - 1) && known(r, c + 1)) || (known(r - 1, c) && known(r + 1, c));
        const int beside = gap(r - 1, c) + gap(r + 1, c) + gap(r, c - 1) + gap(r, c + 1);
        if (!opposite || beside > 1) {
            continue;
        }
        float lo = 1e9F;
        float hi = -1e9F;
        float sum = 0.0F;
        int count = 0;
        for (const auto& [dr, dc] : kNeighbours) {
            if (known(r + dr, c + dc)) {
                const float h = g.height[static_cast<size_t>((r + dr) * g.cols + c + dc)];
                lo = std::min(lo, h);
                hi = std::max(hi, h);
                sum += h;
                ++count;
            }
        }
        if (count >= 3 && hi - lo <= consistency) {
            g.height[i] = sum / static_cast<float>(count);
            g.state[i] = DotState::Interpolated;
        }
    }
    // Two neighbouring missing dots along the grid's edge (a row's or a
    // column's last dots have no neighbour beyond the edge to stand
    // opposite): inside the grid such a pair is bridged by the dots across
    // it, at the edge only by the found dots at both ends of the pair and
    // the whole ring around it, all found and consistent. Something that
    // takes two beams' light and matters casts more than that: a face lit
    // by them shadows the beams behind it, raises or piles up the dots
    // beside it, a hole or drop-off takes the dots beyond its edge as well.
    // A stone that hides two near dots from the camera (a face the camera
    // does not see) leaves every dot around them on the ground.
    const auto ringConsistent = [&](int r0, int c0, int r1, int c1, float& mean) {
        float lo = 1e9F;
        float hi = -1e9F;
        float sum = 0.0F;
        int count = 0;
        for (int r = std::min(r0, r1) - 1; r <= std::max(r0, r1) + 1; ++r) {
            for (int c = std::min(c0, c1) - 1; c <= std::max(c0, c1) + 1; ++c) {
                if (r < 0 || r >= g.rows || c < 0 || c >= g.cols || (r == r0 && c == c0) || (r == r1 && c == c1)) {
                    continue;
                }
                const auto j = static_cast<size_t>(r * g.cols + c);
                if (before[j] != DotState::Found) {
                    return false;
                }
                const float h = g.height[j];
                lo = std::min(lo, h);
                hi = std::max(hi, h);
                sum += h;
                ++count;
            }
        }
        if (count < 4 || hi - lo > consistency) {
            return false;
        }
        mean = sum / static_cast<float>(count);
        return true;
    };
    for (const int m : missing) {
        const int r = m / g.cols;
        const int c = m % g.cols;
        const bool alongRow = (r == 0 || r == g.rows - 1) && gap(r, c) && gap(r, c + 1);
        const bool alongColumn = (c == 0 || c == g.cols - 1) && gap(r, c) && gap(r + 1, c);
        if (!alongRow && !alongColumn) {
            continue;
        }
        const int r1 = alongRow ? r : r + 1;
        const int c1 = alongRow ? c + 1 : c;
        float mean = 0.0F;
        if (!ringConsistent(r, c, r1, c1, mean)) {
            continue;
        }
        for (const auto j : {static_cast<size_t>(r * g.cols + c), static_cast<size_t>(r1 * g.cols + c1)}) {
            g.height[j] = mean;
            g.state[j] = DotState::Interpolated;
        }
    }
}

HazardResult evaluateHazards(const HazardGrid& g, const HazardParams& p)
{
    HazardResult out;
    const auto n = static_cast<size_t>(g.rows * g.cols);
    if (g.rows <= 0 || g.cols <= 0 || g.height.size() != n || g.state.size() != n ||
        g.valid.size() != n || g.u.size() != n || g.v.size() != n || (!g.noise.empty() && g.noise.size() != n) ||
        (!g.lit.empty() && g.lit.size() != n) || (!g.reliable.empty() && g.reliable.size() != n)) {
        return out;
    }
    out.hazard.assign(n, 0);
    fitPlane(g, p, out);
    thread_local FrameOutliers frame;
    frameOutliers(g, p, out, frame);
    Evidence ev;
    missingRules(g, p, out, ev);
    heightAndStepRules(g, p, frame, out, ev);
    rangeRule(g, p, frame, out, ev);
    if (out.obstacle) {
        out.kind = ev.positive >= ev.negative ? ObstacleKind::Positive : ObstacleKind::Negative;
        if (out.rule.rfind("missing", 0) == 0 || out.score >= 1.5F) {
            out.strong = true;
        }
    }
    return out;
}

}  // namespace activelight::vision
