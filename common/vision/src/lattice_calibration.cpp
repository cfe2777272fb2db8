// Calibration of the lattice detector: reference lattice, identities,
// epipolar directions and per-dot reliability and noise from flat-ground frames.
#include "lattice_pipeline.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>

namespace activelight::vision {

namespace {

Status checkFrames(std::span<const cv::Mat> frames)
{
    if (frames.empty()) {
        return Status::error("lattice: calibration needs at least one reference frame");
    }
    for (size_t i = 0; i < frames.size(); ++i) {
        if (frames[i].type() != CV_8UC3 || frames[i].cols < 16 || frames[i].rows < 16) {
            return Status::error("lattice: reference frame " + std::to_string(i) + " must be 8-bit BGR, at least 16x16");
        }
        if (frames[i].size() != frames[0].size()) {
            return Status::error("lattice: reference frame " + std::to_string(i) + " differs in size from frame 0");
        }
    }
    return Status::ok();
}

// Positions for dots the first frame missed, extrapolated from neighbours.
void predictMissing(LatticeModel& model, std::vector<std::uint8_t> known)
{
    const int rows = model.rows;
    const int cols = model.cols;
    auto has = [&](int r, int c) { return r >= 0 && r < rows && c >= 0 && c < cols && known[static_cast<size_t>(r * cols + c)]; };
    auto at = [&](int r, int c) { return model.dots[static_cast<size_t>(r * cols + c)].ref; };
    for (bool changed = true; changed;) {
        changed = false;
        for (int r = 0; r < rows; ++r) {
            for (int c = 0; c < cols; ++c) {
                if (has(r, c)) {
                    continue;
                }
                cv::Point2f sum(0.0F, 0.0F);
                int n = 0;
                const int dirs[4][2] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
                for (const auto& d : dirs) {
                    if (has(r + d[0], c + d[1]) && has(r - d[0], c - d[1])) {
                        sum += 0.5F * (at(r + d[0], c + d[1]) + at(r - d[0], c - d[1]));
                        ++n;
                    } else if (has(r + d[0], c + d[1]) && has(r + 2 * d[0], c + 2 * d[1])) {
                        sum += 2.0F * at(r + d[0], c + d[1]) - at(r + 2 * d[0], c + 2 * d[1]);
                        ++n;
                    }
                }
                if (n > 0) {
                    model.dots[static_cast<size_t>(r * cols + c)].ref = sum * (1.0F / static_cast<float>(n));
                    known[static_cast<size_t>(r * cols + c)] = 1;
                    changed = true;
                }
            }
        }
    }
    for (size_t i = 0; i < model.dots.size(); ++i) {
        model.dots[i].valid = known[i] != 0;
    }
}

float medianOf(std::vector<float> v)
{
    if (v.empty()) {
        return 0.0F;
    }
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

float medianRowSpacing(const LatticeModel& model)
{
    std::vector<float> s;
    for (const auto& d : model.dots) {
        s.push_back(d.rowSpacing);
    }
    std::nth_element(s.begin(), s.begin() + static_cast<long>(s.size() / 2), s.end());
    return s.empty() ? 2.0F : s[s.size() / 2];
}

// Window sizes, search paths and motion references after the reference moved.
void prepareSearch(LatticeModel& model, const LatticeSettings& settings, const cv::Mat& frame, cv::Point2f motion)
{
    estimateEpipolarFromLattice(model, settings.raisedTowardNear);
    const float rowSpacing = medianRowSpacing(model);
    const float spacing = std::min(rowSpacing, model.colSpacing);
    model.halfWindow = settings.window > 0 ? settings.window : std::clamp(static_cast<int>(std::lround(0.45F * spacing)), 1, 3);
    model.bandHalf = std::clamp(0.3F * model.colSpacing, 1.0F, 3.0F);
    buildColumnPaths(model, settings.match.maxShiftRows * rowSpacing + 2.0F);
    model.maxMotionStep = std::max(2.0F, 1.5F * rowSpacing);
    buildMotionReferences(model, frame, motion);
}

Expected<LatticeIndex> indexFrame(const cv::Mat& frame, int maxRows, int maxCols, SpotScorer& scorer)
{
    const auto coarse = findSpots(frame, defaultSpotScorer());
    std::vector<cv::Point2f> centres;
    for (const auto& s : coarse) {
        centres.push_back(s.center);
    }
    scorer = learnSpotScorer(frame, centres);
    const auto refined = findSpots(frame, scorer);
    if (refined.size() >= coarse.size()) {
        centres.clear();
        for (const auto& s : refined) {
            centres.push_back(s.center);
        }
    }
    return indexLattice(centres, maxRows, maxCols);
}

// The links of `index` against the rig's projected pattern: per spot, how
// many rows further than the index has it its right-hand neighbour lies
// (`across`) and its upper neighbour (`along`), measured as the step
// between the two spots minus the rig's step between the beams nearest
// them, along the rig's row step there (NaN where a spot is missing). A
// step between neighbours does not change with the pattern's translation
// (vibration, a bent bracket) and barely with its pose, so it tells a link
// indexed a row off from a right one wherever the whole lattice lies.
LatticeLinks rigLinkOffsets(const LatticeIndex& index, const RigCalibration& rig, cv::Size frameSize)
{
    const auto n = static_cast<size_t>(index.rows * index.cols);
    LatticeLinks out{std::vector<float>(n, std::numeric_limits<float>::quiet_NaN()),
                     std::vector<float>(n, std::numeric_limits<float>::quiet_NaN())};
    auto beams = rigGroundPoints(rig, frameSize);
    if (!beams || beams->size() != static_cast<size_t>(rig.rows * rig.cols) || rig.rows < 2 || rig.cols < 2) {
        return out;
    }
    const auto beam = [&](int r, int c) { return (*beams)[static_cast<size_t>(r * rig.cols + c)]; };
    const auto projected = [](cv::Point2f p) { return p.x > -1e5F; };
    for (int r = 0; r < index.rows; ++r) {
        for (int c = 0; c < index.cols; ++c) {
            const auto a = static_cast<size_t>(r * index.cols + c);
            if (index.found[a] == 0) {
                continue;
            }
            const cv::Point2f p = index.position[a];
            int br = -1;
            int bc = -1;
            float best = std::numeric_limits<float>::max();
            for (int i = 0; i + 1 < rig.rows; ++i) {
                for (int j = 0; j + 1 < rig.cols; ++j) {
                    const cv::Point2f q = beam(i, j);
                    const float d = std::hypot(q.x - p.x, q.y - p.y);
                    if (projected(q) && d < best) {
                        best = d;
                        br = i;
                        bc = j;
                    }
                }
            }
            if (br < 0 || !projected(beam(br, bc + 1)) || !projected(beam(br + 1, bc))) {
                continue;
            }
            const cv::Point2f rowStep = beam(br + 1, bc) - beam(br, bc);
            const float len2 = rowStep.dot(rowStep);
            if (len2 < 1e-6F) {
                continue;
            }
            if (c + 1 < index.cols && index.found[a + 1] != 0) {
                const cv::Point2f d = (index.position[a + 1] - p) - (beam(br, bc + 1) - beam(br, bc));
                out.across[a] = d.dot(rowStep) / len2;
            }
            const size_t up = a + static_cast<size_t>(index.cols);
            if (r + 1 < index.rows && index.found[up] != 0) {
                const cv::Point2f d = (index.position[up] - p) - rowStep;
                out.along[a] = d.dot(rowStep) / len2;
            }
        }
    }
    return out;
}

LatticeModel modelFromIndex(const LatticeIndex& index, const SpotScorer& scorer)
{
    LatticeModel model;
    model.rows = index.rows;
    model.cols = index.cols;
    model.scorer = scorer;
    model.dots.resize(index.position.size());
    for (size_t i = 0; i < model.dots.size(); ++i) {
        model.dots[i].ref = index.position[i];
        model.dots[i].detectRate = 1.0F;
    }
    predictMissing(model, index.found);
    return model;
}

// The lattice from whichever of the first few frames shows most of it, so
// one frame with a merged far row or a missed border dot does not shrink it.
// With a rig and `settings.voteIdentities`, `voted` receives the same
// lattice with its links voted over every calibration frame's own indexing
// where that relabelled any spot (voteLatticeIdentities, each changed link
// also shown by the rig's geometry: rigLinkOffsets).
Expected<LatticeModel> initialModel(std::span<const cv::Mat> frames, const LatticeSettings& settings,
                                    const RigCalibration* rig, size_t& chosen, std::optional<LatticeModel>& voted)
{
    const int maxRows = rig != nullptr ? rig->rows : settings.rows;
    const int maxCols = rig != nullptr ? rig->cols : settings.cols;
    std::vector<std::optional<LatticeIndex>> indexed(frames.size());
    std::optional<Expected<LatticeIndex>> best;
    SpotScorer scorer;
    long bestScore = -1;
    size_t tried = 0;
    for (size_t f = 0; f < std::min<size_t>(frames.size(), 4); ++f) {
        SpotScorer candidateScorer;
        auto index = indexFrame(frames[f], maxRows, maxCols, candidateScorer);
        tried = f + 1;
        if (index && settings.voteIdentities && rig != nullptr) {
            indexed[f] = *index;
        }
        const long score = index ? static_cast<long>(index->rows * index->cols) * 10000 +
                                       std::count(index->found.begin(), index->found.end(), 1)
                                 : -1;
        if (!best || score > bestScore) {
            best = std::move(index);
            bestScore = score;
            scorer = candidateScorer;
            chosen = f;
        }
        if (score >= 0 && score / 10000 == static_cast<long>(maxRows * maxCols)) {
            break;
        }
    }
    auto& index = *best;
    if (!index) {
        return index.status();
    }
    if (index->rows < 3 || index->cols < 3) {
        return Status::error("lattice: only a " + std::to_string(index->rows) + "x" + std::to_string(index->cols) +
                             " lattice of laser dots was found in the reference frames");
    }
    if (settings.voteIdentities && rig != nullptr) {
        // The identities voted over every calibration frame's own indexing:
        // one frame's walk may have taken a wrong link.
        std::vector<LatticeIndex> others;
        for (size_t f = 0; f < frames.size(); ++f) {
            if (f == chosen) {
                continue;
            }
            if (f >= tried) {
                SpotScorer frameScorer;
                if (auto other = indexFrame(frames[f], maxRows, maxCols, frameScorer)) {
                    indexed[f] = std::move(*other);
                }
            }
            if (indexed[f]) {
                others.push_back(std::move(*indexed[f]));
            }
        }
        const LatticeLinks geometry = rigLinkOffsets(*index, *rig, frames[0].size());
        LatticeIndex changed = *index;
        if (voteLatticeIdentities(changed, others, maxRows, maxCols, &geometry) > 0 && changed.rows >= 3 &&
            changed.cols >= 3) {
            voted = modelFromIndex(changed, scorer);
        }
    }
    return modelFromIndex(*index, scorer);
}

// Where the rig's flat-ground pattern lies in the calibration frames, and
// whether its dots are visible there at all. The rig calibration says which
// beam lands where; what it cannot say is the pose of this mounting on this
// ground in these frames (vibration, a bracket bent by a few pixels), so the
// projected pattern is moved to where the frames' spot evidence is strongest.
// Evidence is relative to the local ground and to the frame's own noise,
// never a fixed level: a dot's contrast is the score's 3x3 mean minus its
// mean over about two lattice spacings, and it counts as visible when it
// stands 3 sigma above the same contrast measured midway between the dots
// (median and MAD over the pattern's cells, i.e. the ground the dots lie on,
// with its texture and JPEG blocks).
struct RigPlacement {
    size_t frame = 0;
    cv::Point shift{0, 0};
    float visible = -1.0F;  // fraction of the in-image dots 3 sigma above the ground between dots
    std::vector<float> z;   // per beam: contrast in sigma of the ground between dots (NaN outside)
};

cv::Mat spotContrast(const cv::Mat& frame, const SpotScorer& scorer, int groundSize)
{
    const cv::Mat score = scoreImage(frame, scorer);
    cv::Mat spot;
    cv::Mat ground;
    cv::blur(score, spot, cv::Size(3, 3));
    cv::blur(score, ground, cv::Size(groundSize, groundSize));
    return spot - ground;
}

float contrastAt(const cv::Mat& contrast, cv::Point2f p)
{
    const int x = cvRound(p.x);
    const int y = cvRound(p.y);
    if (x < 1 || y < 1 || x + 1 >= contrast.cols || y + 1 >= contrast.rows) {
        return std::numeric_limits<float>::quiet_NaN();
    }
    return contrast.at<float>(y, x);
}

float robustSpread(std::vector<float> v, float& median)
{
    median = medianOf(v);
    for (float& x : v) {
        x = std::abs(x - median);
    }
    return 1.4826F * medianOf(std::move(v));
}

// The robust level (median) and spread (sigma from the MAD, at least 1e-6) of
// a contrast image, from every second pixel of every second row.
float sampledSpread(const cv::Mat& contrast, float& level)
{
    std::vector<float> sample;
    for (int y = 0; y < contrast.rows; y += 2) {
        const float* row = contrast.ptr<float>(y);
        for (int x = 0; x < contrast.cols; x += 2) {
            sample.push_back(row[x]);
        }
    }
    return std::max(robustSpread(std::move(sample), level), 1e-6F);
}

struct PlacementCounts {
    size_t dots = 0;
    size_t dotsOut = 0;
    size_t cells = 0;
    size_t cellsOut = 0;
    size_t midCols = 0;
    size_t midColsOut = 0;
};

// One-sided Fisher exact test: the probability that `n` draws from
// `n + m` places of which `k + k0` stand out hold at least `k` of them.
double fisherUpper(size_t k, size_t n, size_t k0, size_t m)
{
    const double total = static_cast<double>(n + m);
    const double hits = static_cast<double>(k + k0);
    auto logChoose = [](double a, double b) { return std::lgamma(a + 1.0) - std::lgamma(b + 1.0) - std::lgamma(a - b + 1.0); };
    const double denom = logChoose(total, static_cast<double>(n));
    double p = 0.0;
    for (size_t x = k; x <= std::min(n, k + k0); ++x) {
        const double xd = static_cast<double>(x);
        if (hits - xd > total - static_cast<double>(n)) {
            continue;
        }
        p += std::exp(logChoose(hits, xd) + logChoose(total - hits, static_cast<double>(n) - xd) - denom);
    }
    return std::min(p, 1.0);
}

class RigPatternFit {
public:
    RigPatternFit(std::vector<cv::Point2f> beams, int rows, int cols) : beams_(std::move(beams)), rows_(rows), cols_(cols)
    {
        std::vector<float> across;
        std::vector<float> along;
        for (int r = 0; r < rows_; ++r) {
            for (int c = 0; c < cols_; ++c) {
                if (c + 1 < cols_) {
                    across.push_back(distance(at(r, c), at(r, c + 1)));
                }
                if (r + 1 < rows_) {
                    along.push_back(distance(at(r, c), at(r + 1, c)));
                }
                if (r + 1 < rows_ && c + 1 < cols_) {
                    cells_.push_back(0.25F * (at(r, c) + at(r + 1, c) + at(r, c + 1) + at(r + 1, c + 1)));
                }
                if (c + 1 < cols_) {
                    midCols_.push_back(0.5F * (at(r, c) + at(r, c + 1)));
                }
            }
        }
        colSpacing_ = std::clamp(medianOf(across), 1.0F, 1e3F);
        rowSpacing_ = std::clamp(medianOf(along), 1.0F, 1e3F);
    }

    float spacing() const { return std::min(colSpacing_, rowSpacing_); }
    float rowSpacing() const { return rowSpacing_; }
    float colSpacing() const { return colSpacing_; }

    // The shift (within three lattice steps either way) that puts the most
    // spot evidence under the dots (those of one half of the pattern when
    // `parity` is 0 or 1), and the dots' visibility there.
    RigPlacement place(const cv::Mat& contrast, size_t frame, int parity = -1) const
    {
        RigPlacement best;
        best.frame = frame;
        size_t used = 0;
        for (size_t b = 0; b < beams_.size(); ++b) {
            used += inHalf(b, parity) ? 1 : 0;
        }
        if (used == 0) {
            measure(contrast, best);
            return best;
        }
        float level = 0.0F;
        const float sigma = sampledSpread(contrast, level);
        const int reachX = std::max(6, static_cast<int>(std::ceil(3.0F * colSpacing_)));
        const int reachY = std::max(6, static_cast<int>(std::ceil(3.0F * rowSpacing_)));
        float bestEvidence = -std::numeric_limits<float>::max();
        for (int dy = -reachY; dy <= reachY; ++dy) {
            for (int dx = -reachX; dx <= reachX; ++dx) {
                const cv::Point2f t(static_cast<float>(dx), static_cast<float>(dy));
                float sum = 0.0F;
                size_t inside = 0;
                for (size_t b = 0; b < beams_.size(); ++b) {
                    const float v = inHalf(b, parity) ? contrastAt(contrast, beams_[b] + t) : std::numeric_limits<float>::quiet_NaN();
                    if (!std::isnan(v)) {
                        // Clipped: a bright stone or tile edge under a few
                        // dots must not outweigh the pattern.
                        sum += std::clamp((v - level) / sigma, -2.0F, 4.0F);
                        ++inside;
                    }
                }
                // Most of the pattern must stay in view (a shift that pushes
                // it off the image would be judged on a few dots).
                if (2 * inside < used) {
                    continue;
                }
                const float evidence = sum / static_cast<float>(used);
                if (evidence > bestEvidence) {
                    bestEvidence = evidence;
                    best.shift = cv::Point(dx, dy);
                }
            }
        }
        measure(contrast, best);
        return best;
    }

    // Stand-out counts at a placement: the dots (those of one half when
    // `parity` is 0 or 1), and places of the same ground away from every
    // dot (midway between four dots, and between two neighbours of a row),
    // each 3 sigma above the ground between the dots (median and MAD of the
    // cells), as `measure` judges the dots.
    PlacementCounts counts(const cv::Mat& contrast, const RigPlacement& placement, int parity = -1) const
    {
        PlacementCounts out;
        const cv::Point2f t(placement.shift);
        float level = 0.0F;
        float sigma = 0.0F;
        if (!groundBetweenDots(contrast, t, level, sigma)) {
            return out;
        }
        auto tally = [&](const std::vector<cv::Point2f>& at, size_t& inside, size_t& standing) {
            for (const cv::Point2f& p : at) {
                const float v = contrastAt(contrast, p + t);
                if (!std::isnan(v)) {
                    ++inside;
                    standing += (v - level) / sigma > 3.0F ? 1 : 0;
                }
            }
        };
        for (size_t b = 0; b < beams_.size(); ++b) {
            const float v = inHalf(b, parity) ? contrastAt(contrast, beams_[b] + t) : std::numeric_limits<float>::quiet_NaN();
            if (!std::isnan(v)) {
                ++out.dots;
                out.dotsOut += (v - level) / sigma > 3.0F ? 1 : 0;
            }
        }
        tally(cells_, out.cells, out.cellsOut);
        tally(midCols_, out.midCols, out.midColsOut);
        return out;
    }

    // Positions of the placed beams (off-image ones keep theirs).
    std::vector<cv::Point2f> placed(const RigPlacement& placement) const
    {
        std::vector<cv::Point2f> out;
        for (const cv::Point2f& p : beams_) {
            out.push_back(p + cv::Point2f(placement.shift));
        }
        return out;
    }

private:
    void measure(const cv::Mat& contrast, RigPlacement& placement) const
    {
        const cv::Point2f t(placement.shift);
        placement.z.assign(beams_.size(), std::numeric_limits<float>::quiet_NaN());
        float level = 0.0F;
        float sigma = 0.0F;
        if (!groundBetweenDots(contrast, t, level, sigma)) {
            placement.visible = 0.0F;
            return;
        }
        size_t inside = 0;
        size_t visible = 0;
        for (size_t b = 0; b < beams_.size(); ++b) {
            const float v = contrastAt(contrast, beams_[b] + t);
            if (!std::isnan(v)) {
                placement.z[b] = (v - level) / sigma;
                ++inside;
                visible += placement.z[b] > 3.0F ? 1 : 0;
            }
        }
        placement.visible = inside > 0 ? static_cast<float>(visible) / static_cast<float>(inside) : 0.0F;
    }

    // The ground between the dots at shift `t`: median (`level`) and robust
    // spread (`sigma`) of the contrast midway between four dots; false when
    // fewer than nine such places are in view.
    bool groundBetweenDots(const cv::Mat& contrast, cv::Point2f t, float& level, float& sigma) const
    {
        std::vector<float> between;
        for (const cv::Point2f& q : cells_) {
            const float v = contrastAt(contrast, q + t);
            if (!std::isnan(v)) {
                between.push_back(v);
            }
        }
        if (between.size() < 9) {
            return false;
        }
        sigma = std::max(robustSpread(std::move(between), level), 1e-6F);
        return true;
    }

    static float distance(cv::Point2f a, cv::Point2f b) { return std::hypot(a.x - b.x, a.y - b.y); }
    // Beam b in the half of the pattern `parity` selects (a checkerboard
    // of rows and columns; -1 = every beam).
    bool inHalf(size_t b, int parity) const
    {
        return parity < 0 || static_cast<int>((b / static_cast<size_t>(cols_) + b % static_cast<size_t>(cols_)) % 2) == parity;
    }
    cv::Point2f at(int r, int c) const { return beams_[static_cast<size_t>(r * cols_ + c)]; }

    std::vector<cv::Point2f> beams_;
    std::vector<cv::Point2f> cells_;
    std::vector<cv::Point2f> midCols_;
    int rows_;
    int cols_;
    float colSpacing_ = 1.0F;
    float rowSpacing_ = 1.0F;
};

// Fraction of the dots that must stand out of the ground in the best
// calibration frame for the rig's pattern to be placed on them. Measured on
// the seed-1 matrix with the learned score: dark, dusk and neon scenes
// 0.98-1.0, JPEG quality 1 0.48 (that run indexes from its spots); indoor
// daylight 0.28-0.36 (those runs index from their spots too, and alarm on
// 6.5-10 % of their clear frames); road daylight 0.26-0.35 (placed at a bar of a
// quarter, its clear runs alarmed on 8 of 161 frames: a third of the dots is
// too few to match frame by frame); daylight on grass, sand and mud_rock
// 0-0.18, the ground's chance peaks.
constexpr float kMinVisibleDots = 0.5F;

// The largest chance accepted, for the pattern to be judged as a weak one
// from the mean of the calibration frames, that ground alone made its dots
// stand out as often as they do against the places between them, and the
// smallest that it made those places stand out as often as they do against
// the mean with the pattern unstacked (one-sided Fisher exact tests on the
// counts; docs/lattice.md "Daylight: the pattern in the mean against the
// ground's own chance"). One texture in ten thousand is taken for a
// pattern: a margin below the usual thousandth, as the tests take
// neighbouring places of the ground as independent. Over 116 daylight runs
// rendered with the laser at 0.1 mW the smallest chances were 6e-3 and
// 1e-2, as 116 draws of a valid test give; what keeps a weak pattern's
// clear frames quiet is its own thresholds, measured on the calibration
// frames held out.
constexpr double kMaxGroundChance = 1e-4;

std::string percent(float fraction)
{
    return std::to_string(static_cast<int>(std::lround(100.0F * fraction)));
}

std::string percentOneDecimal(float fraction)
{
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f", 100.0 * static_cast<double>(fraction));
    return text;
}

std::string scientific(double value)
{
    char text[32];
    std::snprintf(text, sizeof(text), "%.1e", value);
    return text;
}

// The mean of the frames, each moved by `shifts[f] - to` (its placement
// onto a common one).
cv::Mat meanOfPlacedFrames(std::span<const cv::Mat> frames, const std::vector<cv::Point>& shifts, cv::Point to)
{
    cv::Mat sum(frames[0].size(), CV_32FC3, cv::Scalar::all(0));
    cv::Mat moved;
    const size_t n = std::min(frames.size(), shifts.size());
    for (size_t f = 0; f < n; ++f) {
        const cv::Point d = shifts[f] - to;
        const cv::Matx23f m(1.0F, 0.0F, static_cast<float>(-d.x), 0.0F, 1.0F, static_cast<float>(-d.y));
        cv::warpAffine(frames[f], moved, m, frames[f].size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
        cv::accumulate(moved, sum);
    }
    cv::Mat mean;
    sum.convertTo(mean, CV_8UC3, 1.0 / static_cast<double>(n));
    return mean;
}

// How the dots fare in the mean of the calibration frames against the
// ground's own chance of standing out, measured on the same mean.
struct MeanVisibility {
    float visible = 0.0F;  // fraction of the dots standing out (every dot placing the pattern)
    size_t dots = 0;       // dots in view held out of their half's placement, and those standing out
    size_t dotsOut = 0;
    size_t between = 0;    // places between the dots in view, and those standing out
    size_t betweenOut = 0;
    size_t ground = 0;     // places of the mean with the pattern unstacked, and those standing out
    size_t groundOut = 0;
    double pDots = 1.0;     // chance of that many dots standing out if the pattern were not at them
    double pBetween = 1.0;  // chance of that many places between them standing out from ground alone
    float dotRate() const { return dots > 0 ? static_cast<float>(dotsOut) / static_cast<float>(dots) : 0.0F; }
    float betweenRate() const { return between > 0 ? static_cast<float>(betweenOut) / static_cast<float>(between) : 0.0F; }
    float groundRate() const { return ground > 0 ? static_cast<float>(groundOut) / static_cast<float>(ground) : 0.0F; }
};

// Visibility of the dots in the mean of the frames, each moved by its own
// placement onto the best frame's: the ground moves between frames (the
// rover drives) while the pattern does not, so the mean shows dots too
// faint for any single frame. Judged against the places of the same mean
// that hold no dot: midway between four dots and between two neighbours
// of a row (the ground with its texture and JPEG blocks, averaged as the
// dots are). Placing the pattern picks the shift where the dots stand out
// most, which on texture alone raises their rate over that of the places
// between them; so each half of the dots (a checkerboard) places the
// pattern, per frame and on the mean, and only the other half is counted.
// The places between the dots must in turn stand out no more often than
// the mean's places do with the pattern unstacked (each frame moved by
// its own placement plus its own offset within one lattice cell): a rig
// of another pattern puts its dots partly on the real spots and leaves
// the others' light between them.
MeanVisibility meanFrameVisibility(std::span<const cv::Mat> frames, const RigPatternFit& fit,
                                   const std::vector<RigPlacement>& placements, const RigPlacement& best,
                                   const SpotScorer& scorer, int groundSize)
{
    MeanVisibility out;
    std::vector<cv::Point> shifts;
    std::vector<cv::Mat> contrasts;
    for (size_t f = 0; f < frames.size() && f < placements.size(); ++f) {
        shifts.push_back(placements[f].shift);
        contrasts.push_back(spotContrast(frames[f], scorer, groundSize));
    }
    out.visible = fit.place(spotContrast(meanOfPlacedFrames(frames, shifts, best.shift), scorer, groundSize), best.frame).visible;
    for (int half = 0; half < 2; ++half) {
        std::vector<cv::Point> own;
        for (size_t f = 0; f < contrasts.size(); ++f) {
            own.push_back(fit.place(contrasts[f], f, half).shift);
        }
        const cv::Point to = own[std::min(best.frame, own.size() - 1)];
        const cv::Mat contrast = spotContrast(meanOfPlacedFrames(frames, own, to), scorer, groundSize);
        const RigPlacement at = fit.place(contrast, best.frame, half);
        const PlacementCounts c = fit.counts(contrast, at, 1 - half);
        out.dots += c.dots;
        out.dotsOut += c.dotsOut;
        out.between += c.cells + c.midCols;
        out.betweenOut += c.cellsOut + c.midColsOut;
        std::vector<cv::Point> unstacked = own;
        for (size_t f = 0; f < unstacked.size(); ++f) {
            unstacked[f] += cv::Point(cvRound(fit.colSpacing() * static_cast<float>(f % 5) / 5.0F),
                                      cvRound(fit.rowSpacing() * static_cast<float>((f / 5) % 2) / 2.0F));
        }
        const PlacementCounts g = fit.counts(spotContrast(meanOfPlacedFrames(frames, unstacked, to), scorer, groundSize), at);
        out.ground += g.dots + g.cells + g.midCols;
        out.groundOut += g.dotsOut + g.cellsOut + g.midColsOut;
    }
    out.pDots = fisherUpper(out.dotsOut, out.dots, out.betweenOut, out.between);
    out.pBetween = fisherUpper(out.betweenOut, out.between, out.groundOut, out.ground);
    return out;
}

// Spot contrast in robust sigma of the whole frame (median and MAD of every
// second pixel), as the placement weighs it.
cv::Mat sigmaContrast(const cv::Mat& frame, const SpotScorer& scorer, int groundSize)
{
    const cv::Mat contrast = spotContrast(frame, scorer, groundSize);
    float level = 0.0F;
    const float sigma = sampledSpread(contrast, level);
    return (contrast - level) / sigma;
}

// A dot's contrast, clipped so a bright stone or tile edge counts as a
// bright dot at most (NaN out of view).
float weakContrastAt(const cv::Mat& z, cv::Point2f p)
{
    const float v = contrastAt(z, p);
    return std::isnan(v) ? v : std::clamp(v, -4.0F, 8.0F);
}

// The group of `side` x `side` neighbouring dots whose deviations `d` (one
// per dot, NaN = out of view; a group needs all of its dots) sum lowest
// (highest with `highest`), in units of the sum's spread (the square root
// of the group's dots).
float extremeWeakGroup(const std::vector<float>& d, int rows, int cols, int side, bool highest, int& atRow, int& atCol)
{
    float extreme = highest ? -std::numeric_limits<float>::max() : std::numeric_limits<float>::max();
    atRow = -1;
    atCol = -1;
    for (int r = 0; r + side <= rows; ++r) {
        for (int c = 0; c + side <= cols; ++c) {
            float sum = 0.0F;
            bool complete = true;
            for (int i = 0; i < side && complete; ++i) {
                for (int j = 0; j < side; ++j) {
                    const float v = d[static_cast<size_t>((r + i) * cols + c + j)];
                    if (std::isnan(v)) {
                        complete = false;
                        break;
                    }
                    sum += v;
                }
            }
            const float z = sum / static_cast<float>(side);
            if (complete && (highest ? z > extreme : z < extreme)) {
                extreme = z;
                atRow = r;
                atCol = c;
            }
        }
    }
    return atRow < 0 ? 0.0F : extreme;
}

// Light gained is judged on the deviations capped at this many spreads
// either way: a face turned to the laser (a raised object's front, a
// trench's far wall) brightens the spots over many beams at once, each by
// a spread or two, while a bright stone or a tile edge lifts a few dots by
// many spreads; capped, such a few cannot make a group's sum on their own.
// Light lost needs no cap: a dot can lose no more than its own light (its
// contrast is clipped at -4 sigma).
constexpr float kWeakGainCap = 3.0F;

// `d` with every deviation capped at kWeakGainCap spreads either way.
std::vector<float> cappedForGain(std::vector<float> d)
{
    for (float& v : d) {
        if (!std::isnan(v)) {
            v = std::clamp(v, -kWeakGainCap, kWeakGainCap);
        }
    }
    return d;
}

// The group's extreme deviation of `d` (the capped deviations for a group
// judged on light gained).
float weakGroupDeviation(const std::vector<float>& d, const std::vector<float>& capped, int rows, int cols,
                         const WeakGroup& group, int& atRow, int& atCol)
{
    return group.gained ? extremeWeakGroup(capped, rows, cols, group.side, true, atRow, atCol)
                        : extremeWeakGroup(d, rows, cols, group.side, false, atRow, atCol);
}

// The frame's common deviation (the median over the dots in view: the
// camera's gain, the laser's power, the light on the ground under the whole
// pattern) taken out of every dot's: only light lost or gained by some dots
// and not by the others is evidence.
void removeCommonDeviation(std::vector<float>& d)
{
    std::vector<float> seen;
    for (float v : d) {
        if (!std::isnan(v)) {
            seen.push_back(v);
        }
    }
    if (seen.empty()) {
        return;
    }
    const float common = medianOf(std::move(seen));
    for (float& v : d) {
        v -= common;
    }
}

// Blocks of 3x3 dots (an obstacle hiding about three beams by three) and of
// 6x6 (one spanning more of the pattern: a trench, a drop-off or a wall
// gathers twice the evidence there), each judged on light lost and on light
// gained.
std::vector<WeakGroup> weakGroupSizes(int rows, int cols)
{
    std::vector<WeakGroup> groups;
    for (bool gained : {false, true}) {
        for (int side : {3, 6}) {
            if (side <= rows && side <= cols) {
                groups.push_back({side, gained ? 1.0F : -1.0F, gained});
            }
        }
    }
    return groups;
}

// The group departing furthest relative to its threshold, after the frame's
// common deviation is taken out of `d`; groups judged on light gained only
// with `lightGained`.
WeakFrame worstWeakFrame(std::vector<float> d, int rows, int cols, const std::vector<WeakGroup>& groups, bool lightGained)
{
    WeakFrame out;
    removeCommonDeviation(d);
    const std::vector<float> capped = lightGained ? cappedForGain(d) : std::vector<float>();
    float worstRatio = 0.0F;
    for (const WeakGroup& g : groups) {
        if (g.gained && !lightGained) {
            continue;
        }
        int r = -1;
        int c = -1;
        const float deficit = weakGroupDeviation(d, capped, rows, cols, g, r, c);
        const float ratio = deficit / g.threshold;
        if (r >= 0 && (out.row < 0 || ratio > worstRatio)) {
            worstRatio = ratio;
            out.deficit = deficit;
            out.threshold = g.threshold;
            out.row = r;
            out.col = c;
            out.side = g.side;
            out.gained = g.gained;
        }
    }
    return out;
}

// The pattern of dots visible only in the mean of the calibration frames:
// per dot the mean and spread of its contrast over the frames (each at its
// own placement), and per group the deviation that is evidence: twice the
// median, over the frames, of the worst group deviation (lowest for light
// lost, highest of the capped deviations for light gained) of a frame
// against the mean of the other frames (what chance gives on flat ground,
// measured on the rig's own frames).
WeakPattern weakPattern(std::span<const cv::Mat> frames, const RigPatternFit& fit, const std::vector<RigPlacement>& placements,
                        const RigPlacement& best, const SpotScorer& scorer, int groundSize, int rows, int cols)
{
    WeakPattern weak;
    const size_t nf = std::min(frames.size(), placements.size());
    // The calibration pose: the median placement (one frame's placement may
    // sit a few pixels off, and live motion is searched around this pose).
    std::vector<float> xs;
    std::vector<float> ys;
    for (size_t f = 0; f < nf; ++f) {
        xs.push_back(static_cast<float>(placements[f].shift.x));
        ys.push_back(static_cast<float>(placements[f].shift.y));
    }
    RigPlacement pose = best;
    pose.shift = cv::Point(cvRound(medianOf(xs)), cvRound(medianOf(ys)));
    weak.refs = fit.placed(pose);
    weak.groundSize = groundSize;
    const size_t n = weak.refs.size();
    std::vector<std::vector<float>> z(nf, std::vector<float>(n, std::numeric_limits<float>::quiet_NaN()));
    for (size_t f = 0; f < nf; ++f) {
        const cv::Mat contrast = sigmaContrast(frames[f], scorer, groundSize);
        const cv::Point2f d(placements[f].shift - pose.shift);
        for (size_t b = 0; b < n; ++b) {
            z[f][b] = weakContrastAt(contrast, weak.refs[b] + d);
        }
    }
    weak.meanZ.assign(n, std::numeric_limits<float>::quiet_NaN());
    weak.weight.assign(n, 0.0F);
    std::vector<float> variances;
    for (size_t b = 0; b < n; ++b) {
        double sum = 0.0;
        double sq = 0.0;
        size_t seen = 0;
        for (size_t f = 0; f < nf; ++f) {
            if (!std::isnan(z[f][b])) {
                sum += z[f][b];
                sq += static_cast<double>(z[f][b]) * z[f][b];
                ++seen;
            }
        }
        if (2 * seen < nf || seen == 0) {
            continue;
        }
        const double mean = sum / static_cast<double>(seen);
        weak.meanZ[b] = static_cast<float>(mean);
        weak.weight[b] = std::max(weak.meanZ[b], 0.0F);
        variances.push_back(static_cast<float>(std::max(0.0, sq / static_cast<double>(seen) - mean * mean)));
    }
    weak.spread = std::max(std::sqrt(medianOf(variances)), 1e-3F);
    weak.groups = weakGroupSizes(rows, cols);
    std::vector<std::vector<float>> worst(weak.groups.size());
    for (size_t f = 0; f < nf; ++f) {
        std::vector<float> d(n, std::numeric_limits<float>::quiet_NaN());
        for (size_t b = 0; b < n; ++b) {
            if (std::isnan(weak.meanZ[b]) || std::isnan(z[f][b])) {
                continue;
            }
            double others = 0.0;
            int m = 0;
            for (size_t g = 0; g < nf; ++g) {
                if (g != f && !std::isnan(z[g][b])) {
                    others += z[g][b];
                    ++m;
                }
            }
            if (m > 0) {
                // The held-out frame against the mean of m others: spread sqrt(1 + 1/m).
                d[b] = static_cast<float>((z[f][b] - others / m) / (weak.spread * std::sqrt(1.0 + 1.0 / m)));
            }
        }
        removeCommonDeviation(d);
        const std::vector<float> capped = cappedForGain(d);
        for (size_t g = 0; g < weak.groups.size(); ++g) {
            int r = 0;
            int c = 0;
            worst[g].push_back(weakGroupDeviation(d, capped, rows, cols, weak.groups[g], r, c));
        }
    }
    for (size_t g = 0; g < weak.groups.size(); ++g) {
        const float twice = 2.0F * medianOf(worst[g]);
        weak.groups[g].threshold = weak.groups[g].gained ? std::max(twice, 1.0F) : std::min(twice, -1.0F);
    }
    weak.reach = std::max(1, static_cast<int>(0.5F * fit.rowSpacing()));
    return weak;
}

// With a rig calibration: the rig's pattern placed on the calibration frame
// where its dots stand out most, the spot score learned from the dots that
// do. Fails with the measured visibility when the dots cannot be told from
// the ground in any frame. With `weakOnly` the pattern is judged as a weak
// one (groups of dots against the calibration mean) whatever its best
// frame shows, or not at all: the error then says why.
Expected<LatticeModel> rigInitialModel(std::span<const cv::Mat> frames, const RigCalibration& rig, size_t& chosen,
                                       std::vector<float>& visibleRate, bool weakOnly = false)
{
    auto beams = rigGroundPoints(rig, frames[0].size());
    if (!beams) {
        return beams.status();
    }
    const cv::Rect image(0, 0, frames[0].cols, frames[0].rows);
    size_t inImage = 0;
    for (const cv::Point2f& p : *beams) {
        inImage += image.contains(cv::Point(cvRound(p.x), cvRound(p.y))) ? 1 : 0;
    }
    if (inImage < 9) {
        return Status::error("lattice: the rig calibration projects only " + std::to_string(inImage) +
                             " of its laser dots into the image");
    }
    const RigPatternFit fit(*beams, rig.rows, rig.cols);
    const int groundSize = std::max(5, static_cast<int>(std::lround(2.0F * fit.spacing())) | 1);
    std::vector<RigPlacement> all;
    auto bestPlacement = [&](const SpotScorer& scorer) {
        RigPlacement best;
        all.clear();
        for (size_t f = 0; f < frames.size(); ++f) {
            all.push_back(fit.place(spotContrast(frames[f], scorer, groundSize), f));
            if (all.back().visible > best.visible) {
                best = all.back();
            }
        }
        return best;
    };
    const RigPlacement coarse = bestPlacement(defaultSpotScorer());
    // The colour score from the quarter of the dots that stood out most
    // under the default score (the clearest spots, as the spot indexing
    // learns it from; weak dots on green or grey ground would teach it the
    // ground's colour), then the placement again with it.
    const std::vector<cv::Point2f> placed = fit.placed(coarse);
    std::vector<std::pair<float, size_t>> byContrast;
    for (size_t b = 0; b < placed.size(); ++b) {
        if (!std::isnan(coarse.z[b])) {
            byContrast.emplace_back(coarse.z[b], b);
        }
    }
    std::sort(byContrast.begin(), byContrast.end(), std::greater<>());
    std::vector<cv::Point2f> clearest;
    for (size_t k = 0; k < byContrast.size() && (k < 8 || 4 * k < byContrast.size()); ++k) {
        clearest.push_back(placed[byContrast[k].second]);
    }
    const SpotScorer learned = learnSpotScorer(frames[coarse.frame], clearest);
    const RigPlacement best = bestPlacement(learned);
    if (best.visible < kMinVisibleDots || weakOnly) {
        const MeanVisibility mean = meanFrameVisibility(frames, fit, all, best, learned, groundSize);
        std::string reason = "lattice: the laser dots are not visible in the reference frames (at the rig's dot positions " +
                             percent(best.visible) + " % of the dots stand out of the ground between them, at least " +
                             percent(kMinVisibleDots) + " % needed; in the mean of the " + std::to_string(frames.size()) +
                             " frames " + percent(mean.visible) + " %, each half of the dots placed by the other " +
                             std::to_string(mean.dotsOut) + " of " + std::to_string(mean.dots) + " (" +
                             percentOneDecimal(mean.dotRate()) + " %) against " + std::to_string(mean.betweenOut) + " of " +
                             std::to_string(mean.between) + " places between them (" + percentOneDecimal(mean.betweenRate()) +
                             " %): chance of that from the ground alone " + scientific(mean.pDots) + ", at most " +
                             scientific(kMaxGroundChance) + " needed";
        if (!(mean.pDots <= kMaxGroundChance)) {
            return Status::error(reason + ")");
        }
        if (mean.pBetween <= kMaxGroundChance) {
            return Status::error(reason + "; but the places between them stand out too, " + percentOneDecimal(mean.betweenRate()) +
                                 " % against " + percentOneDecimal(mean.groundRate()) +
                                 " % with the pattern unstacked (chance " + scientific(mean.pBetween) +
                                 "): the rig's pattern is not the one in view)");
        }
        // The dots are there but too faint to match one frame at a time:
        // judged by groups of dots against the calibration mean.
        LatticeModel model;
        model.rows = rig.rows;
        model.cols = rig.cols;
        model.scorer = learned;
        model.weak = weakPattern(frames, fit, all, best, learned, groundSize, rig.rows, rig.cols);
        model.dots.resize(placed.size());
        cv::Rect box;
        for (size_t i = 0; i < model.dots.size(); ++i) {
            model.dots[i].ref = model.weak->refs[i];
            model.dots[i].valid = !std::isnan(model.weak->meanZ[i]);
            model.dots[i].detectRate = 1.0F;
            if (model.dots[i].valid) {
                const cv::Rect at(cvRound(model.dots[i].ref.x), cvRound(model.dots[i].ref.y), 1, 1);
                box = box.area() > 0 ? (box | at) : at;
            }
        }
        const int margin = model.weak->reach + model.weak->groundSize;
        model.patternBox = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) & image;
        chosen = best.frame;
        return model;
    }
    chosen = best.frame;
    LatticeModel model;
    model.rows = rig.rows;
    model.cols = rig.cols;
    model.scorer = learned;
    model.dots.resize(placed.size());
    const std::vector<cv::Point2f> refs = fit.placed(best);
    // Per dot the fraction of the frames it stood out in (at each frame's own placement).
    visibleRate.assign(placed.size(), 0.0F);
    for (const RigPlacement& p : all) {
        for (size_t b = 0; b < p.z.size(); ++b) {
            visibleRate[b] += p.z[b] > 3.0F ? 1.0F / static_cast<float>(all.size()) : 0.0F;
        }
    }
    const cv::Rect interior(2, 2, image.width - 4, image.height - 4);
    for (size_t i = 0; i < model.dots.size(); ++i) {
        model.dots[i].ref = refs[i];
        model.dots[i].valid = interior.contains(cv::Point(cvRound(refs[i].x), cvRound(refs[i].y)));
        model.dots[i].detectRate = 1.0F;
    }
    return model;
}


// A flat-ground reference lattice is a smooth image of the beam grid (a
// projective map of a regular grid, bent a little by the lens and the
// pattern optics): a cubic polynomial in (row, column), fitted robustly.
// Under weak laser light the indexing and matching sometimes lock a few dots,
// or a run of them, onto ground texture or a neighbouring row; those leave
// the smooth surface by a good fraction of a row spacing.
class LatticeSurface {
public:
    LatticeSurface(int rows, int cols) : rows_(rows), cols_(cols) {}

    bool fit(const LatticeModel& model)
    {
        std::vector<cv::Point2f> refs;
        std::vector<cv::Vec<double, kTerms>> basis;
        std::vector<double> prior;
        for (size_t i = 0; i < model.dots.size(); ++i) {
            const DotModel& dot = model.dots[i];
            if (dot.valid) {
                refs.push_back(dot.ref);
                basis.push_back(terms(static_cast<int>(i) / cols_, static_cast<int>(i) % cols_));
                prior.push_back(std::max(0.05F, dot.detectRate));
            }
        }
        if (refs.size() < 3 * kTerms) {
            return false;
        }
        std::vector<double> weight = prior;
        double scale = 1.0;
        for (int iteration = 0; iteration < 10; ++iteration) {
            cv::Matx<double, kTerms, kTerms> ata = cv::Matx<double, kTerms, kTerms>::zeros();
            cv::Vec<double, kTerms> bx;
            cv::Vec<double, kTerms> by;
            for (size_t k = 0; k < refs.size(); ++k) {
                ata += weight[k] * (basis[k] * basis[k].t());
                bx += weight[k] * refs[k].x * basis[k];
                by += weight[k] * refs[k].y * basis[k];
            }
            if (!cv::solve(ata, bx, cx_, cv::DECOMP_CHOLESKY) || !cv::solve(ata, by, cy_, cv::DECOMP_CHOLESKY)) {
                return false;
            }
            std::vector<float> residual;
            for (size_t k = 0; k < refs.size(); ++k) {
                residual.push_back(static_cast<float>(cv::norm(cv::Point2d(refs[k]) - evaluate(basis[k]))));
            }
            // Robust scale: the median residual, floored at a tenth of a pixel
            // (sub-pixel references fit that well where the surface is right).
            scale = std::max(0.1, 1.4826 * medianOf(residual));
            for (size_t k = 0; k < refs.size(); ++k) {
                const double r = residual[k] / (2.0 * scale);
                weight[k] = prior[k] / (1.0 + r * r);
            }
        }
        scale_ = static_cast<float>(scale);
        return true;
    }

    cv::Point2f at(int r, int c) const
    {
        const cv::Point2d p = evaluate(terms(r, c));
        return {static_cast<float>(p.x), static_cast<float>(p.y)};
    }

    // Image distance between neighbouring rows of the surface at (r, c).
    float rowSpacing(int r, int c) const
    {
        const cv::Point2d a = evaluate(terms(r, c, -0.5));
        const cv::Point2d b = evaluate(terms(r, c, 0.5));
        return static_cast<float>(cv::norm(b - a));
    }

    float scale() const { return scale_; }

private:
    static constexpr int kTerms = 10;

    cv::Vec<double, kTerms> terms(int r, int c, double dr = 0.0) const
    {
        const double u = 2.0 * (r + dr) / std::max(1, rows_ - 1) - 1.0;
        const double v = 2.0 * c / std::max(1, cols_ - 1) - 1.0;
        return {1.0, u, v, u * u, u * v, v * v, u * u * u, u * u * v, u * v * v, v * v * v};
    }

    cv::Point2d evaluate(const cv::Vec<double, kTerms>& b) const { return {b.dot(cx_), b.dot(cy_)}; }

    int rows_;
    int cols_;
    cv::Vec<double, kTerms> cx_;
    cv::Vec<double, kTerms> cy_;
    float scale_ = 0.0F;
};

// Dots whose reference left the lattice surface by more than 0.4 row
// spacings were locked onto the wrong spot (a neighbouring row, two rows
// swapped by the indexing, ground texture), and dots not seen reliably have
// only an extrapolated reference: both take the surface's position and get
// another chance, so the next pass measures them where the beam lands.
void regulariseReferences(LatticeModel& model)
{
    LatticeSurface surface(model.rows, model.cols);
    if (!surface.fit(model)) {
        return;
    }
    for (size_t i = 0; i < model.dots.size(); ++i) {
        DotModel& dot = model.dots[i];
        const int r = static_cast<int>(i) / model.cols;
        const int c = static_cast<int>(i) % model.cols;
        const cv::Point2f expected = surface.at(r, c);
        const float gate = std::max(3.0F * surface.scale(), 0.4F * surface.rowSpacing(r, c));
        if (!dot.valid || std::hypot(dot.ref.x - expected.x, dot.ref.y - expected.y) > gate) {
            dot.ref = expected;
            dot.valid = true;
        }
    }
}

// The ground's stray peaks on the column paths of the calibration frames,
// per row of the pattern: every peak of a path that is not the match of the
// dot nearest it within a third of a row spacing of that dot's place (peaks
// left over, and peaks a dot took a row or so from its own spot where that
// spot made none), its strength relative to that dot's calibration peak.
// Calibration frames show flat ground, so these are what the ground offers
// a dot whose own spot does not stand out.
class StrayPeaks {
public:
    explicit StrayPeaks(int rows) : strength_(static_cast<size_t>(std::max(rows, 0))), slots_(strength_.size(), 0) {}

    void add(const LatticeModel& model, const FrameMatch& match, cv::Point2f motion)
    {
        for (int c = 0; c < model.cols && static_cast<size_t>(c + 1) < match.columnPeaks.size(); ++c) {
            const ColumnPath& path = model.columns[static_cast<size_t>(c)];
            for (const int r : path.rows) {
                ++slots_[static_cast<size_t>(r)];
            }
            for (int p = match.columnPeaks[static_cast<size_t>(c)]; p < match.columnPeaks[static_cast<size_t>(c) + 1]; ++p) {
                const cv::Point2f at = match.peakCenter[static_cast<size_t>(p)];
                size_t nearest = 0;
                float best = std::numeric_limits<float>::max();
                for (const int r : path.rows) {
                    const auto d = static_cast<size_t>(r * model.cols + c);
                    const cv::Point2f e = expectedPosition(model, d, motion, match.deform);
                    const float dist = std::hypot(at.x - e.x, at.y - e.y);
                    if (dist < best) {
                        best = dist;
                        nearest = d;
                    }
                }
                if (best == std::numeric_limits<float>::max()) {
                    continue;
                }
                const DotModel& dot = model.dots[nearest];
                const bool own = match.found[nearest] && match.measured[nearest] == at &&
                                 best <= dot.rowSpacing / 3.0F;
                if (!own) {
                    strength_[nearest / static_cast<size_t>(model.cols)].push_back(
                        match.peakStrength[static_cast<size_t>(p)] / dot.peak);
                }
            }
        }
    }

    // DotModel::strayLevel of every dot: the relative strength that stray
    // peaks reach or exceed at `rate` per dot and frame in its row and the
    // rows either side (one row's paths hold too few peaks in ten frames),
    // times the dot's calibration peak; 0 where fewer are that strong.
    void assign(LatticeModel& model, float rate) const
    {
        const auto rows = static_cast<int>(strength_.size());
        std::vector<float> band;
        for (int r = 0; r < rows; ++r) {
            band.clear();
            long slots = 0;
            for (int q = std::max(0, r - 1); q <= std::min(rows - 1, r + 1); ++q) {
                band.insert(band.end(), strength_[static_cast<size_t>(q)].begin(), strength_[static_cast<size_t>(q)].end());
                slots += slots_[static_cast<size_t>(q)];
            }
            float level = 0.0F;
            const double reach = std::ceil(static_cast<double>(rate) * static_cast<double>(slots));
            const auto k = static_cast<size_t>(std::max(0.0, reach - 1.0));
            if (rate > 0.0F && slots > 0 && k < band.size()) {
                std::nth_element(band.begin(), band.begin() + static_cast<long>(k), band.end(), std::greater<>());
                level = band[k];
            }
            for (int c = 0; c < model.cols; ++c) {
                DotModel& dot = model.dots[static_cast<size_t>(r * model.cols + c)];
                dot.strayLevel = level * dot.peak;
            }
        }
    }

private:
    std::vector<std::vector<float>> strength_;
    std::vector<long> slots_;
};

// One pass over the calibration frames: each dot's reference becomes the
// robust mean of its motion-compensated positions (zero motion = the frames'
// mean pose), its reliability the fraction of frames it was found in.
Status referencePass(const CalibrationInput& input, LatticeModel& model, std::vector<cv::Point2f>& motions,
                     cv::Point2f& motion)
{
    const size_t n = model.dots.size();
    std::vector<std::vector<cv::Point2f>> seen(n);
    std::vector<float> peak(n, 0.0F);
    motions.clear();
    FrameMatch match;
    // The frames' mean deformation (zero without a deformation fit).
    cv::Matx22f meanDeform = cv::Matx22f::zeros();
    // Calibration frames show flat ground by definition: any displacement
    // beyond the scatter is a wrong match, so it costs as much as leaving a
    // stray peak unmatched.
    LatticeSettings flat = input.settings;
    flat.match.displacedCost = std::max(flat.match.displacedCost, 0.5F * flat.match.skipCost);
    flat.match.followRuns = false;
    // The references being measured are not yet known to lie on their
    // spots (rig-grown beams start at their projections): an end row
    // matched off them is no sign of an alias here, only a missing one.
    flat.displacedEndRows = false;
    // Every calibration frame's first match is made at its coarse motion.
    flat.coarseColumns = 0;
    flat.rematchPx = kRematchPx;
    flat.aliasRematchPx = kRematchPx;
    // On flat ground every smooth displacement of the pattern is rig
    // motion: the deformation (pitch stretching the rows' spacing, roll
    // turning them) is fitted in every calibration frame, and what it moves
    // is compensated like the translation.
    if (flat.deformPx <= 0.0F && model.deforms) {
        flat.deformPx = flat.deformTrialPx;
    }
    for (const cv::Mat& frame : input.frames) {
        motion = meanShiftMotion(frame, model, motion);
        motion = matchWithMotion(frame, model, flat, motion, match);
        motions.push_back(motion);
        meanDeform += match.deform * (1.0F / static_cast<float>(input.frames.size()));
        for (size_t i = 0; i < n; ++i) {
            if (match.found[i]) {
                // Motion-compensated: the deformation is removed as well.
                seen[i].push_back(match.measured[i] - (expectedPosition(model, i, motion, match.deform) - model.dots[i].ref));
                peak[i] += match.peak[i];
            }
        }
    }
    const auto frames = static_cast<float>(input.frames.size());
    cv::Point2f meanMotion(0.0F, 0.0F);
    for (const auto& m : motions) {
        meanMotion += m * (1.0F / frames);
    }
    for (auto& m : motions) {
        m -= meanMotion;
    }
    for (size_t i = 0; i < n; ++i) {
        DotModel& dot = model.dots[i];
        std::vector<cv::Point2f>& p = seen[i];
        dot.detectRate = static_cast<float>(p.size()) / frames;
        dot.valid = dot.valid && dot.detectRate >= 0.5F;
        if (p.empty()) {
            continue;
        }
        // Median, then the mean of the measurements within a third of the
        // row spacing of it (wrong-row matches lie a whole row away).
        std::vector<float> xs;
        std::vector<float> ys;
        for (const auto& q : p) {
            xs.push_back(q.x);
            ys.push_back(q.y);
        }
        const cv::Point2f median(medianOf(xs), medianOf(ys));
        const float gate = std::max(1.0F, 0.35F * dot.rowSpacing);
        cv::Point2f sum(0.0F, 0.0F);
        int used = 0;
        for (const auto& q : p) {
            if (std::hypot(q.x - median.x, q.y - median.y) <= gate) {
                sum += q;
                ++used;
            }
        }
        const cv::Point2f centre = used > 0 ? sum * (1.0F / static_cast<float>(used)) : median;
        double sq = 0.0;
        double sxx = 0.0;
        double sxy = 0.0;
        for (const auto& q : p) {
            if (std::hypot(q.x - median.x, q.y - median.y) <= gate) {
                sq += static_cast<double>((q.y - centre.y) * (q.y - centre.y));
                sxx += static_cast<double>((q.x - centre.x) * (q.x - centre.x));
                sxy += static_cast<double>((q.x - centre.x) * (q.y - centre.y));
            }
        }
        // Floor: a few frames of a steady dot say little about its scatter.
        const double dof = std::max(1, used - 1);
        dot.positionNoise = std::max(0.25F, static_cast<float>(std::sqrt(sq / dof)));
        dot.positionCov = cv::Vec3f(static_cast<float>(sxx / dof), static_cast<float>(sxy / dof),
                                    static_cast<float>(sq / dof));
        // The mean pose includes the frames' mean deformation: the
        // compensated positions are in the pose of the references they were
        // matched against, which a live frame's deformation would otherwise
        // have to carry on average.
        dot.ref = centre + meanMotion + meanDeform * (centre - model.deformOrigin);
        dot.detectRate = static_cast<float>(used) / frames;
        dot.valid = dot.valid && dot.detectRate >= 0.5F;
        dot.peak = std::max(peak[i] / static_cast<float>(p.size()), 1e-3F);
    }
    if (std::count_if(model.dots.begin(), model.dots.end(), [](const DotModel& d) { return d.valid; }) < 9) {
        return Status::error("lattice: fewer than 9 laser dots were seen reliably in the reference frames");
    }
    return Status::ok();
}

}  // namespace

namespace {

// The reference passes, the rig's identities and the calibration frames'
// shifts from an initial model indexed on frame `chosen`. With
// `visibleRate` (per rig beam), dots that stood out of the ground in fewer
// than half the frames are no evidence.
Expected<CalibrationResult> calibrateOnce(const CalibrationInput& input, LatticeModel model, size_t chosen,
                                          const std::vector<float>* visibleRate)
{
    const cv::Mat& first = input.frames[chosen];
    prepareSearch(model, input.settings, first, cv::Point2f(0.0F, 0.0F));
    if (input.rig != nullptr && extendToRig(model, *input.rig, first.size())) {
        prepareSearch(model, input.settings, first, cv::Point2f(0.0F, 0.0F));
    }

    // Every frame against the current reference, twice: a dot matched one row
    // off in some frames must not pull its reference between two spots, so
    // each reference is the mean of the measurements near their median.
    std::vector<cv::Point2f> motions;
    cv::Point2f motion(0.0F, 0.0F);
    // Two passes from a model whose search is prepared; the references are
    // regularised between them and the search prepared again after each.
    const auto measureTwice = [&]() -> Status {
        for (int pass = 0; pass < 2; ++pass) {
            if (pass > 0) {
                if (input.rig != nullptr && input.settings.referencesFromRig) {
                    checkReferencesAgainstRig(model, *input.rig, first.size());
                }
                regulariseReferences(model);
                prepareSearch(model, input.settings, first, motions[chosen]);
            }
            if (auto status = referencePass(input, model, motions, motion); !status) {
                return status;
            }
        }
        prepareSearch(model, input.settings, first, motions[chosen]);
        return Status::ok();
    };
    if (auto status = measureTwice(); !status) {
        return status;
    }
    // The passes may have moved the lattice onto other spots than the first
    // frame's indexing (weak spots, stray rows): if the rig now places it
    // elsewhere, it is regrown there and measured again.
    bool regrown = false;
    if (input.rig != nullptr && extendToRig(model, *input.rig, first.size())) {
        regrown = true;
        prepareSearch(model, input.settings, first, motions[chosen]);
        if (auto status = measureTwice(); !status) {
            return status;
        }
    }
    if (visibleRate != nullptr && !regrown && visibleRate->size() == model.dots.size()) {
        for (size_t i = 0; i < model.dots.size(); ++i) {
            model.dots[i].valid = model.dots[i].valid && (*visibleRate)[i] >= 0.5F;
        }
        prepareSearch(model, input.settings, first, motions[chosen]);
    }

    if (input.rig != nullptr) {
        if (auto status = applyRigCalibration(model, *input.rig, first.size()); !status) {
            return status;
        }
    }

    CalibrationResult result;
    const size_t n = model.dots.size();
    FrameMatch match;
    ScorePlane plane;
    StrayPeaks strays(model.rows);
    LatticeSettings reference = input.settings;
    reference.coarseColumns = 0;
    reference.rematchPx = kRematchPx;
    reference.aliasRematchPx = kRematchPx;
    std::vector<double> cellSum(n, 0.0);
    std::vector<double> cellSq(n, 0.0);
    std::vector<int> cellCount(n, 0);
    for (const cv::Mat& frame : input.frames) {
        plane.reset(frame, model.scorer);
        motion = meanShiftMotion(plane, model, motion);
        motion = matchWithMotion(plane, model, reference, motion, match);
        std::vector<float> shifts(n, std::numeric_limits<float>::quiet_NaN());
        const HazardGrid grid = heightGrid(model, match, motion, input.settings.besideLineNoEvidence);
        for (size_t i = 0; i < n; ++i) {
            if (grid.state[i] == DotState::Found) {
                shifts[i] = (match.measured[i] - expectedPosition(model, i, motion, match.deform)).dot(model.dots[i].raised);
            }
            const float light = cellLight(plane, model, i, expectedPosition(model, i, motion, match.deform));
            if (std::isfinite(light)) {
                cellSum[i] += light;
                cellSq[i] += static_cast<double>(light) * light;
                ++cellCount[i];
            }
        }
        result.shifts.push_back(std::move(shifts));
        strays.add(model, match, motion);
    }
    strays.assign(model, input.settings.weakMatchRate);
    for (size_t i = 0; i < n; ++i) {
        DotModel& dot = model.dots[i];
        if (cellCount[i] < 2) {
            dot.cellMean = 0.0F;
            dot.cellSpread = std::numeric_limits<float>::infinity();
            continue;
        }
        const double k = cellCount[i];
        const double mean = cellSum[i] / k;
        dot.cellMean = static_cast<float>(mean);
        dot.cellSpread = static_cast<float>(std::sqrt(std::max(0.0, (cellSq[i] - k * mean * mean) / (k - 1.0))));
    }
    model.blockStep = blockCodedStep(input.frames, model.patternBox);
    result.model = std::move(model);
    return result;
}

// Calibrated with the translation alone and, with a deformation prior
// (`deformTrialPx`), once more with the deformation fitted in every
// calibration frame (pitch stretching the rows' spacing, roll turning the
// rows, on a mounting where the vibration does so). Those frames show flat
// ground, so a smooth field that puts clearly more dots on their spots
// (at least half a row more per frame on average) is rig motion, and that
// calibration is kept and marks the model as deforming; where the
// translation explains the frames about as well, a deformation would only
// fit noise and mismatches (the thesis rig: the translation leaves 2 mm
// height RMS), and the translation is kept.
Expected<CalibrationResult> calibrateFrom(const CalibrationInput& input, LatticeModel model, size_t chosen,
                                          const std::vector<float>* visibleRate)
{
    if (input.settings.deformTrialPx <= 0.0F || input.settings.deformPx > 0.0F) {
        return calibrateOnce(input, std::move(model), chosen, visibleRate);
    }
    LatticeModel deforming = model;
    deforming.deforms = true;
    model.deforms = false;
    auto translation = calibrateOnce(input, std::move(model), chosen, visibleRate);
    auto deformed = calibrateOnce(input, std::move(deforming), chosen, visibleRate);
    if (!deformed) {
        return translation;
    }
    const float need = 0.5F * static_cast<float>(deformed->model.cols);
    if (!translation || expectedDots(deformed->model) >= expectedDots(translation->model) + need) {
        return deformed;
    }
    return translation;
}

// A calibration from the spot indexing whose reference lattice expects
// fewer dots per frame than this fraction of the pattern (the detection
// rates of its valid dots summed; every valid dot in block-coded frames)
// watches too little of the ground to call it clear: it is refused with
// the reason (with a rig, the rig's placement is tried next, which has its
// own visibility bar, kMinVisibleDots), so the detector answers "not
// ready" rather than "no obstacle" while blind. Spot indexing can settle on
// a few stray spots and a corner of the pattern (a 2 km/h indoor daylight
// run: 61 valid dots, 33 expected of 400). Over the 632 matched
// calibrations of the seed 1-3 matrices, /work/var-dev and a further
// daylight set the found dots per calibration frame were at least 158 of
// 400 (JPEG quality 1, mud_rock daylight) apart from that run (docs/lattice.md
// "Calibration: a corner of the pattern is not a calibration").
constexpr float kMinExpectedDots = 0.25F;

// The error for a lattice that expects too few dots, empty when it expects
// enough. The pattern is the rig's (the model takes its rows and columns)
// or, without a rig, the lattice.rows x lattice.cols the settings give:
// spot indexing that finds a corner of it builds a smaller model.
std::string tooFewExpected(const LatticeModel& model, const CalibrationInput& input)
{
    // In heavily block-coded frames a dot whose spot is lost is still
    // watched, by the light of its cell (section "Heavily block-coded
    // frames" of docs/lattice.md): every valid
    // dot counts there.
    const float expected =
        model.blockStep > 0.0F
            ? static_cast<float>(std::count_if(model.dots.begin(), model.dots.end(), [](const DotModel& d) { return d.valid; }))
            : expectedDots(model);
    const int pattern = std::max(model.rows * model.cols, input.rig ? 0 : input.settings.rows * input.settings.cols);
    if (pattern <= 0 || expected >= kMinExpectedDots * static_cast<float>(pattern)) {
        return {};
    }
    return "lattice: the reference lattice watches only " + std::to_string(static_cast<int>(std::lround(expected))) +
           " of the pattern's " + std::to_string(pattern) + " dots per frame, at least " +
           std::to_string(static_cast<int>(std::ceil(kMinExpectedDots * static_cast<float>(pattern)))) + " needed";
}

}  // namespace

Expected<CalibrationResult> calibrateLattice(const CalibrationInput& input)
{
    if (auto status = checkFrames(input.frames); !status) {
        return status;
    }
    size_t chosen = 0;
    std::optional<LatticeModel> voted;
    auto indexed = initialModel(input.frames, input.settings, input.rig, chosen, voted);
    Expected<CalibrationResult> result = indexed ? calibrateFrom(input, std::move(*indexed), chosen, nullptr)
                                                 : Expected<CalibrationResult>(indexed.status());
    if (result) {
        if (std::string blind = tooFewExpected(result->model, input); !blind.empty()) {
            result = Status::error(blind + " (spot indexing)");
        }
    }
    if (voted && result && input.rig != nullptr) {
        // The lattice with the voted links, measured the same way, is kept
        // where clearly more of its references (half a row of dots) end on
        // the rig's beams: both start from the same frame's spots, and the
        // passes after the indexing repair some wrong links on their own.
        // Where the indexed lattice does not calibrate at all, the rig's
        // placement below decides as before.
        auto alternative = calibrateFrom(input, std::move(*voted), chosen, nullptr);
        if (alternative && tooFewExpected(alternative->model, input).empty()) {
            const cv::Size size = input.frames[0].size();
            const float need = 0.5F * static_cast<float>(input.rig->cols);
            if (referencesOnRig(alternative->model, *input.rig, size) >= referencesOnRig(result->model, *input.rig, size) + need) {
                result = std::move(alternative);
            }
        }
    }
    if (result || input.rig == nullptr) {
        return result;
    }
    // The spots found over the whole frame did not index into the rig's
    // pattern (too few stood out of textured ground, or stray ones joined
    // the walk): place the rig's pattern where the frames' spot evidence is
    // strongest instead, keeping only the dots that stand out.
    std::vector<float> visibleRate;
    auto placed = rigInitialModel(input.frames, *input.rig, chosen, visibleRate);
    if (!placed) {
        return Status::error(placed.status().message() + "; spot indexing: " + result.status().message());
    }
    placed->rigPlaced = true;
    if (placed->weak) {
        CalibrationResult weak;
        weak.model = std::move(*placed);
        return weak;
    }
    auto fallback = calibrateFrom(input, std::move(*placed), chosen, &visibleRate);
    if (!fallback) {
        return Status::error(fallback.status().message() + " (the rig's pattern placed on the frames); spot indexing: " +
                             result.status().message());
    }
    if (!tooFewExpected(fallback->model, input).empty()) {
        // Placed where half the dots stand out of one frame, but matched
        // frame by frame the lattice finds too few of them to watch the
        // pattern (the same bar as for the spot indexing): the dots are
        // judged in groups against the calibration mean instead, where the
        // mean of the frames shows them. Where it does not, the matched
        // lattice stays.
        size_t weakChosen = 0;
        std::vector<float> unused;
        auto weak = rigInitialModel(input.frames, *input.rig, weakChosen, unused, true);
        if (weak && weak->weak) {
            weak->rigPlaced = true;
            CalibrationResult judged;
            judged.model = std::move(*weak);
            return judged;
        }
    }
    return fallback;
}

WeakFrame judgeWeakFrame(const cv::Mat& frameBgr, const LatticeModel& model, bool lightGained)
{
    WeakFrame out;
    if (!model.weak) {
        return out;
    }
    const WeakPattern& weak = *model.weak;
    const cv::Mat z = sigmaContrast(frameBgr, model.scorer, weak.groundSize);
    const size_t n = weak.refs.size();
    // The common motion: the shift near the calibration pose that puts the
    // most contrast under the dots, each weighted by its calibration mean
    // (the bright near rows and the pattern's edges decide; with 400 dots of
    // about one sigma the sum is strong where no dot is).
    float bestEvidence = -std::numeric_limits<float>::max();
    for (int dy = -weak.reach; dy <= weak.reach; ++dy) {
        for (int dx = -weak.reach; dx <= weak.reach; ++dx) {
            const cv::Point2f t(static_cast<float>(dx), static_cast<float>(dy));
            float sum = 0.0F;
            size_t inside = 0;
            for (size_t b = 0; b < n; ++b) {
                const float v = contrastAt(z, weak.refs[b] + t);
                if (!std::isnan(v)) {
                    sum += weak.weight[b] * std::clamp(v, -2.0F, 4.0F);
                    ++inside;
                }
            }
            if (2 * inside >= n && sum > bestEvidence) {
                bestEvidence = sum;
                out.motion = t;
            }
        }
    }
    std::vector<float> d(n, std::numeric_limits<float>::quiet_NaN());
    for (size_t b = 0; b < n; ++b) {
        const float v = weakContrastAt(z, weak.refs[b] + out.motion);
        if (!std::isnan(v) && !std::isnan(weak.meanZ[b])) {
            d[b] = (v - weak.meanZ[b]) / weak.spread;
        }
    }
    const cv::Point2f motion = out.motion;
    out = worstWeakFrame(std::move(d), model.rows, model.cols, weak.groups, lightGained);
    out.motion = motion;
    return out;
}

void assignCalibrationNoise(LatticeModel& model, const std::vector<std::vector<float>>& shifts,
                            const HazardParams& params)
{
    const size_t n = model.dots.size();
    std::vector<double> sq(n, 0.0);
    std::vector<int> count(n, 0);
    // Per frame the plane residual of every found valid dot (NaN otherwise).
    std::vector<std::vector<float>> residuals;
    for (const auto& frame : shifts) {
        HazardGrid grid;
        grid.rows = model.rows;
        grid.cols = model.cols;
        for (size_t i = 0; i < n; ++i) {
            const DotModel& dot = model.dots[i];
            const bool found = i < frame.size() && std::isfinite(frame[i]);
            grid.height.push_back(found ? heightFromShift(dot, frame[i], model.metric) : 0.0F);
            grid.state.push_back(found ? DotState::Found : DotState::Missing);
            grid.valid.push_back(dot.valid ? 1 : 0);
            grid.u.push_back(dot.groundX);
            grid.v.push_back(dot.groundY);
        }
        const HazardResult r = evaluateHazards(grid, params);
        std::vector<float>& kept = residuals.emplace_back(n, std::numeric_limits<float>::quiet_NaN());
        for (size_t i = 0; i < n && !r.residual.empty(); ++i) {
            if (grid.state[i] == DotState::Found) {
                sq[i] += static_cast<double>(r.residual[i]) * r.residual[i];
                ++count[i];
                if (grid.valid[i]) {
                    kept[i] = r.residual[i];
                }
            }
        }
    }
    std::vector<float> sigma(n, 0.0F);
    std::vector<float> seen;
    for (size_t i = 0; i < n; ++i) {
        if (count[i] > 1) {
            sigma[i] = static_cast<float>(std::sqrt(sq[i] / (count[i] - 1)));
            seen.push_back(sigma[i]);
        }
    }
    float pooled = 0.0F;
    if (!seen.empty()) {
        std::nth_element(seen.begin(), seen.begin() + static_cast<long>(seen.size() / 2), seen.end());
        pooled = seen[seen.size() / 2];
    }
    // Few frames make one dot's estimate noisy: shrink it towards the pooled value.
    constexpr double kPrior = 3.0;
    for (size_t i = 0; i < n; ++i) {
        const double k = std::max(0, count[i] - 1);
        model.dots[i].noise = static_cast<float>(std::sqrt((k * sigma[i] * sigma[i] + kPrior * pooled * pooled) / (k + kPrior)));
    }
    // How often a found dot of flat ground exceeds its height threshold
    // (mismatched to stray light, a JPEG block or a neighbouring row), each
    // frame held out: its dots' thresholds from the noise of the other
    // frames, as a live frame's come from the calibration frames. (With
    // itself included, a dot's noise absorbs its own mismatch: five RMS of
    // ten samples always exceed the largest.)
    long outliers = 0;
    long found = 0;
    for (const std::vector<float>& frame : residuals) {
        for (size_t i = 0; i < n; ++i) {
            if (!std::isfinite(frame[i])) {
                continue;
            }
            ++found;
            const double r2 = static_cast<double>(frame[i]) * frame[i];
            const double k = std::max(0, count[i] - 2);
            const double own = k > 0.0 ? std::max(0.0, sq[i] - r2) / k : 0.0;
            const auto noise = static_cast<float>(std::sqrt((k * own + kPrior * pooled * pooled) / (k + kPrior)));
            const float threshold = std::max(params.heightThreshold, params.noiseFactor * noise);
            outliers += std::abs(frame[i]) > threshold ? 1 : 0;
        }
    }
    model.outlierRate = found > 0 ? static_cast<float>(outliers) / static_cast<float>(found) : 0.0F;
}

}  // namespace activelight::vision
