// The lattice detector's reference model: epipolar directions (from the
// lattice or the rig), metric height tables, column search paths and the
// references of the motion estimators.
#include "lattice_model.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace activelight::vision {

namespace {

float length(cv::Point2f v)
{
    return std::hypot(v.x, v.y);
}

cv::Point2f unit(cv::Point2f v)
{
    const float n = length(v);
    return n > 1e-6F ? v * (1.0F / n) : cv::Point2f(0.0F, -1.0F);
}

float medianOf(std::vector<float> v, float fallback)
{
    if (v.empty()) {
        return fallback;
    }
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
    return v[mid];
}

// ys at x, linear between the entries of the ascending xs; the search for
// x's interval starts at entry `hint` (any value: where x usually lies).
float interpolate(const std::vector<float>& xs, const std::vector<float>& ys, float x, size_t hint)
{
    if (xs.empty()) {
        return 0.0F;
    }
    if (!(x > xs.front())) {
        return ys.front();
    }
    if (x >= xs.back()) {
        return ys.back();
    }
    // The first entry above x (std::upper_bound's): bracketed by doubling
    // steps from the hint, xs[lo] <= x < xs[hi], then searched in between.
    const size_t n = xs.size();
    size_t lo = 0;
    size_t hi = n - 1;
    const size_t h = std::min(hint, n - 1);
    if (xs[h] > x) {
        hi = h;
        for (size_t step = 1; hi > step; step *= 2) {
            if (!(xs[hi - step] > x)) {
                lo = hi - step;
                break;
            }
            hi -= step;
        }
    } else {
        lo = h;
        for (size_t step = 1; lo + step < n - 1; step *= 2) {
            if (xs[lo + step] > x) {
                hi = lo + step;
                break;
            }
            lo += step;
        }
    }
    const auto it = std::upper_bound(xs.begin() + static_cast<long>(lo) + 1, xs.begin() + static_cast<long>(hi), x);
    const auto k = static_cast<size_t>(it - xs.begin());
    const float f = (x - xs[k - 1]) / std::max(xs[k] - xs[k - 1], 1e-6F);
    return ys[k - 1] + f * (ys[k] - ys[k - 1]);
}

// Shift/height/range tables of one beam: the beam's points from below the
// ground to near the laser, projected into the image.
bool beamTables(const RigCalibration& rig, const cv::Vec3d& direction, DotModel& dot)
{
    const cv::Vec3d& origin = rig.laserOrigin;
    if (direction[2] >= -1e-6 || origin[2] <= 0.0) {
        return false;
    }
    auto pointAt = [&](double h) { return origin + direction * ((h - origin[2]) / direction[2]); };
    cv::Point2d q0;
    cv::Point2d q1;
    if (!projectToImage(rig, pointAt(0.0), q0) || !projectToImage(rig, pointAt(0.05), q1)) {
        return false;
    }
    const cv::Point2f e = unit(cv::Point2f(static_cast<float>(q1.x - q0.x), static_cast<float>(q1.y - q0.y)));
    std::vector<float> s;
    std::vector<float> h;
    std::vector<float> x;
    auto sample = [&](double height, cv::Point2d& q) {
        if (!projectToImage(rig, pointAt(height), q)) {
            return false;
        }
        return true;
    };
    // Downwards (negative heights) then upwards, each while the shift stays monotonic.
    std::vector<float> downS;
    std::vector<float> downH;
    std::vector<float> downX;
    float last = 0.0F;
    for (double height = -0.01; height >= -1.5; height -= 0.01) {
        cv::Point2d q;
        if (!sample(height, q)) {
            break;
        }
        const float shift = static_cast<float>((q.x - q0.x) * e.x + (q.y - q0.y) * e.y);
        if (shift >= last) {
            break;
        }
        last = shift;
        downS.push_back(shift);
        downH.push_back(static_cast<float>(height));
        downX.push_back(static_cast<float>(pointAt(height)[0]));
    }
    for (size_t k = downS.size(); k-- > 0;) {
        s.push_back(downS[k]);
        h.push_back(downH[k]);
        x.push_back(downX[k]);
    }
    s.push_back(0.0F);
    h.push_back(0.0F);
    x.push_back(static_cast<float>(pointAt(0.0)[0]));
    last = 0.0F;
    for (double height = 0.01; height <= 0.9 * origin[2]; height += 0.01) {
        cv::Point2d q;
        if (!sample(height, q)) {
            break;
        }
        const float shift = static_cast<float>((q.x - q0.x) * e.x + (q.y - q0.y) * e.y);
        if (shift <= last) {
            break;
        }
        last = shift;
        s.push_back(shift);
        h.push_back(static_cast<float>(height));
        x.push_back(static_cast<float>(pointAt(height)[0]));
    }
    dot.raised = e;
    dot.groundIndex = downS.size();
    dot.shiftTable = std::move(s);
    dot.heightTable = std::move(h);
    dot.rangeTable = std::move(x);
    const cv::Vec3d ground = pointAt(0.0);
    dot.groundX = static_cast<float>(ground[0]);
    dot.groundY = static_cast<float>(ground[1]);
    return true;
}

}  // namespace

void updateAcrossNoise(LatticeModel& model)
{
    std::vector<float> noise;
    for (const DotModel& dot : model.dots) {
        if (dot.valid) {
            noise.push_back(acrossNoise(dot));
        }
    }
    model.acrossNoise = medianOf(noise, 0.25F);
}

void estimateEpipolarFromLattice(LatticeModel& model, bool raisedTowardNear)
{
    const int rows = model.rows;
    const int cols = model.cols;
    auto at = [&](int r, int c) -> DotModel& { return model.dots[static_cast<size_t>(r * cols + c)]; };
    std::vector<cv::Point2f> along(model.dots.size());
    std::vector<float> spacing(model.dots.size(), 1.0F);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const int lo = std::max(0, r - 1);
            const int hi = std::min(rows - 1, r + 1);
            const cv::Point2f d = at(hi, c).ref - at(lo, c).ref;
            along[static_cast<size_t>(r * cols + c)] = unit(d);
            spacing[static_cast<size_t>(r * cols + c)] = std::max(0.5F, length(d) / static_cast<float>(std::max(1, hi - lo)));
        }
    }
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            // Smoothed over the column neighbours: one noisy dot does not tilt its line.
            cv::Point2f sum(0.0F, 0.0F);
            for (int k = std::max(0, r - 1); k <= std::min(rows - 1, r + 1); ++k) {
                sum += along[static_cast<size_t>(k * cols + c)];
            }
            DotModel& dot = at(r, c);
            const cv::Point2f towardFar = unit(sum);
            dot.raised = raisedTowardNear ? -towardFar : towardFar;
            dot.rowSpacing = spacing[static_cast<size_t>(r * cols + c)];
            dot.groundX = static_cast<float>(c);
            dot.groundY = static_cast<float>(r);
            dot.shiftTable.clear();
            dot.heightTable.clear();
            dot.rangeTable.clear();
        }
    }
    std::vector<float> lateral;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c + 1 < cols; ++c) {
            lateral.push_back(length(at(r, c + 1).ref - at(r, c).ref));
        }
    }
    model.colSpacing = medianOf(lateral, 4.0F);
    // Lattice steps in the near half, where the coarse motion is anchored.
    std::vector<float> cx;
    std::vector<float> cy;
    std::vector<float> rx;
    std::vector<float> ry;
    const int nearRows = std::max(2, (rows + 1) / 2);
    for (int r = 0; r < std::min(rows, nearRows); ++r) {
        for (int c = 0; c < cols; ++c) {
            if (c + 1 < cols) {
                const cv::Point2f d = at(r, c + 1).ref - at(r, c).ref;
                cx.push_back(d.x);
                cy.push_back(d.y);
            }
            if (r + 1 < rows) {
                const cv::Point2f d = at(r + 1, c).ref - at(r, c).ref;
                rx.push_back(d.x);
                ry.push_back(d.y);
            }
        }
    }
    model.colStep = cv::Point2f(medianOf(cx, model.colSpacing), medianOf(cy, 0.0F));
    model.rowStep = cv::Point2f(medianOf(rx, 0.0F), medianOf(ry, -model.colSpacing));
    model.metric = false;
    updateAcrossNoise(model);
}

namespace {

// The rig with its intrinsics scaled to the frame size, and each beam's
// flat-ground point projected into the image (far off-image when it has none).
struct RigProjection {
    RigCalibration rig;
    std::vector<cv::Point2f> projected;
};

Expected<RigProjection> projectRig(const RigCalibration& original, cv::Size frameSize, const LatticeModel& model)
{
    if (original.width <= 0 || original.height <= 0 || original.fx <= 0.0 || original.fy <= 0.0) {
        return Status::error("rig calibration: width, height, fx and fy must be positive");
    }
    const double sx = static_cast<double>(frameSize.width) / original.width;
    const double sy = static_cast<double>(frameSize.height) / original.height;
    if (std::abs(sx - sy) > 0.01 * sx) {
        return Status::error("rig calibration is for " + std::to_string(original.width) + "x" +
                             std::to_string(original.height) + ", frames are " +
                             std::to_string(frameSize.width) + "x" + std::to_string(frameSize.height) +
                             " (different aspect ratio)");
    }
    RigProjection out{original, {}};
    RigCalibration& rig = out.rig;
    rig.fx *= sx;
    rig.fy *= sy;
    rig.cx *= sx;
    rig.cy *= sy;
    if (rig.rows < model.rows || rig.cols < model.cols ||
        rig.beamDirections.size() != static_cast<size_t>(rig.rows * rig.cols)) {
        return Status::error("rig calibration: beam_directions must hold rows*cols beams and the rig must have at least the " +
                             std::to_string(model.rows) + "x" + std::to_string(model.cols) + " dots seen");
    }
    out.projected.assign(rig.beamDirections.size(), cv::Point2f(-1e6F, -1e6F));
    for (size_t b = 0; b < out.projected.size(); ++b) {
        const cv::Vec3d& d = rig.beamDirections[b];
        if (d[2] < -1e-6) {
            const cv::Vec3d g = rig.laserOrigin + d * (-rig.laserOrigin[2] / d[2]);
            cv::Point2d q;
            if (projectToImage(rig, g, q)) {
                out.projected[b] = cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y));
            }
        }
    }
    return out;
}

// Which beams the seen dots are. A regular grid fits itself shifted by a
// row or a column almost as well as in place (the perspective changes the
// spacing only a little from one row to the next: the median residual after
// removing the best translation differs by a few hundredths of a pixel
// between offsets), so the fitted shape alone cannot tell the identities
// apart; the rig calibration also says where on the image the flat-ground
// dots land. The offset chosen puts the references closest to their
// projections without a free translation, among the offsets whose shape
// fits about as well as the best (median residual after the translation at
// most 1.5 times the best's plus 0.1 px). With `allowOutside`, the seen lattice may also reach beyond
// the rig's pattern by up to a quarter of its rows and columns: a row or
// column of stray peaks indexed beside the real pattern (a tile edge, a band
// of light) then maps outside the rig, so it is no beam.
struct BeamOffset {
    int dr = 0;
    int dc = 0;
    cv::Point2f translation{0.0F, 0.0F};  // reference minus projection (median)
    float error = std::numeric_limits<float>::max();  // median residual after the translation, pixels
    float absolute = std::numeric_limits<float>::max();  // median distance reference-projection, pixels
};

BeamOffset findBeamOffset(const LatticeModel& model, const RigProjection& projection, bool allowOutside)
{
    const RigCalibration& rig = projection.rig;
    const int slackRows = allowOutside ? model.rows / 4 : 0;
    const int slackCols = allowOutside ? model.cols / 4 : 0;
    std::vector<BeamOffset> candidates;
    size_t mostMapped = 0;
    std::vector<size_t> mapped;
    for (int dr = -slackRows; dr <= rig.rows - model.rows + slackRows; ++dr) {
        for (int dc = -slackCols; dc <= rig.cols - model.cols + slackCols; ++dc) {
            std::vector<float> ex;
            std::vector<float> ey;
            std::vector<float> distance;
            for (int r = 0; r < model.rows; ++r) {
                for (int c = 0; c < model.cols; ++c) {
                    const DotModel& dot = model.dots[static_cast<size_t>(r * model.cols + c)];
                    const int br = r + dr;
                    const int bc = c + dc;
                    if (!dot.valid || br < 0 || br >= rig.rows || bc < 0 || bc >= rig.cols) {
                        continue;
                    }
                    const cv::Point2f p = projection.projected[static_cast<size_t>(br * rig.cols + bc)];
                    ex.push_back(dot.ref.x - p.x);
                    ey.push_back(dot.ref.y - p.y);
                    distance.push_back(std::hypot(ex.back(), ey.back()));
                }
            }
            if (ex.empty()) {
                continue;
            }
            const float mx = medianOf(ex, 0.0F);
            const float my = medianOf(ey, 0.0F);
            std::vector<float> residual;
            for (size_t k = 0; k < ex.size(); ++k) {
                residual.push_back(std::hypot(ex[k] - mx, ey[k] - my));
            }
            candidates.push_back(BeamOffset{dr, dc, cv::Point2f(mx, my), medianOf(residual, std::numeric_limits<float>::max()),
                                            medianOf(distance, std::numeric_limits<float>::max())});
            mapped.push_back(ex.size());
            mostMapped = std::max(mostMapped, ex.size());
        }
    }
    float bestShape = std::numeric_limits<float>::max();
    for (size_t k = 0; k < candidates.size(); ++k) {
        // Offsets that leave most of the seen dots outside the rig explain less.
        if (4 * mapped[k] >= 3 * mostMapped) {
            bestShape = std::min(bestShape, candidates[k].error);
        }
    }
    BeamOffset best;
    for (size_t k = 0; k < candidates.size(); ++k) {
        const BeamOffset& c = candidates[k];
        if (4 * mapped[k] >= 3 * mostMapped && c.error <= 1.5F * bestShape + 0.1F && c.absolute < best.absolute) {
            best = c;
        }
    }
    return best;
}

}  // namespace

bool extendToRig(LatticeModel& model, const RigCalibration& original, cv::Size frameSize)
{
    const auto projection = projectRig(original, frameSize, model);
    if (!projection) {
        return false;
    }
    const RigCalibration& rig = projection->rig;
    const BeamOffset offset = findBeamOffset(model, *projection, true);
    if (!(offset.error < 0.5F * model.colSpacing) ||
        (model.rows == rig.rows && model.cols == rig.cols && offset.dr == 0 && offset.dc == 0)) {
        return false;
    }
    const cv::Rect image(0, 0, frameSize.width, frameSize.height);
    std::vector<DotModel> dots(static_cast<size_t>(rig.rows * rig.cols));
    for (int r = 0; r < rig.rows; ++r) {
        for (int c = 0; c < rig.cols; ++c) {
            const auto k = static_cast<size_t>(r * rig.cols + c);
            const int mr = r - offset.dr;
            const int mc = c - offset.dc;
            if (mr >= 0 && mr < model.rows && mc >= 0 && mc < model.cols) {
                dots[k] = model.dots[static_cast<size_t>(mr * model.cols + mc)];
                continue;
            }
            dots[k].ref = projection->projected[k] + offset.translation;
            dots[k].valid = image.contains(cv::Point(cvRound(dots[k].ref.x), cvRound(dots[k].ref.y)));
        }
    }
    model.rows = rig.rows;
    model.cols = rig.cols;
    model.dots = std::move(dots);
    return true;
}

int checkReferencesAgainstRig(LatticeModel& model, const RigCalibration& original, cv::Size frameSize)
{
    const auto projection = projectRig(original, frameSize, model);
    if (!projection || model.rows != projection->rig.rows || model.cols != projection->rig.cols) {
        return 0;
    }
    const BeamOffset offset = findBeamOffset(model, *projection, false);
    if (!(offset.error < 0.5F * model.colSpacing) || offset.dr != 0 || offset.dc != 0) {
        return 0;
    }
    // reference - projection = a + B (projection - centre), by Cauchy IRLS
    // with the detection rates as prior weights.
    std::vector<size_t> used;
    std::vector<cv::Point2f> offsets;
    cv::Point2f centre(0.0F, 0.0F);
    for (size_t i = 0; i < model.dots.size(); ++i) {
        if (model.dots[i].valid && projection->projected[i].x > -1e5F) {
            used.push_back(i);
            offsets.push_back(model.dots[i].ref - projection->projected[i]);
            centre += projection->projected[i];
        }
    }
    if (used.size() < 9) {
        return 0;
    }
    centre *= 1.0F / static_cast<float>(used.size());
    const auto basis = [&](size_t i) {
        const cv::Point2f q = projection->projected[i] - centre;
        return cv::Vec3d(1.0, q.x / 100.0, q.y / 100.0);
    };
    // Started from the densest cluster of offsets: the dots indexed right
    // agree to about a pixel, a block indexed a row off lies a row spacing away.
    const float rowSpacing = std::max(1.0F, length(model.rowStep));
    size_t densest = 0;
    cv::Point2f start = offset.translation;
    for (const cv::Point2f& o : offsets) {
        size_t count = 0;
        cv::Point2f sum(0.0F, 0.0F);
        for (const cv::Point2f& q : offsets) {
            if (length(q - o) < 0.25F * rowSpacing) {
                ++count;
                sum += q;
            }
        }
        if (count > densest) {
            densest = count;
            start = sum * (1.0F / static_cast<float>(count));
        }
    }
    std::vector<double> prior;
    prior.reserve(used.size());
    for (size_t i : used) {
        prior.push_back(std::max(0.05F, model.dots[i].detectRate));
    }
    std::vector<double> weight = prior;
    cv::Vec3d ax(start.x, 0.0, 0.0);
    cv::Vec3d ay(start.y, 0.0, 0.0);
    double scale = 1.0;
    std::vector<float> residual(used.size());
    for (int iteration = 0; iteration < 10; ++iteration) {
        std::vector<float> near;
        for (size_t k = 0; k < used.size(); ++k) {
            const cv::Vec3d b = basis(used[k]);
            residual[k] = static_cast<float>(std::hypot(offsets[k].x - b.dot(ax), offsets[k].y - b.dot(ay)));
            if (residual[k] < 0.4F * rowSpacing) {
                near.push_back(residual[k]);
            }
        }
        // Scale from the dots near the fit (a tenth of a pixel at least), so
        // a large block a row off does not widen it.
        scale = std::max(0.1, 1.4826 * medianOf(near, 1.0F));
        for (size_t k = 0; k < used.size(); ++k) {
            const double r = residual[k] / (2.0 * scale);
            weight[k] = prior[k] / (1.0 + r * r);
        }
        cv::Matx33d ata = cv::Matx33d::zeros();
        cv::Vec3d bx(0.0, 0.0, 0.0);
        cv::Vec3d by(0.0, 0.0, 0.0);
        for (size_t k = 0; k < used.size(); ++k) {
            const cv::Vec3d b = basis(used[k]);
            ata += weight[k] * (b * b.t());
            bx += weight[k] * offsets[k].x * b;
            by += weight[k] * offsets[k].y * b;
        }
        if (!cv::solve(ata, bx, ax, cv::DECOMP_CHOLESKY) || !cv::solve(ata, by, ay, cv::DECOMP_CHOLESKY)) {
            return 0;
        }
    }
    // Each valid dot labelled by the whole row step it lies off the field
    // (+1 / -1, within a third of a spacing of it; 0 otherwise).
    const float gate = std::max(3.0F * static_cast<float>(scale), 0.4F * rowSpacing);
    const size_t n = model.dots.size();
    std::vector<cv::Point2f> expected(n, cv::Point2f(0.0F, 0.0F));
    std::vector<int> step(n, 0);
    for (size_t i = 0; i < n; ++i) {
        if (projection->projected[i].x < -1e5F) {
            continue;
        }
        const cv::Vec3d b = basis(i);
        expected[i] = projection->projected[i] + cv::Point2f(static_cast<float>(b.dot(ax)), static_cast<float>(b.dot(ay)));
        const cv::Point2f off = model.dots[i].ref - expected[i];
        if (!model.dots[i].valid || length(off) <= gate) {
            continue;
        }
        if (length(off - model.rowStep) < rowSpacing / 3.0F) {
            step[i] = 1;
        } else if (length(off + model.rowStep) < rowSpacing / 3.0F) {
            step[i] = -1;
        }
    }
    // Only blocks are moved: dots a row off the same way, connected along
    // rows and columns, spanning at least two columns (a block of columns
    // indexed onto the neighbouring beams). A lone dot off the field is as
    // likely a spot on texture as a beam indexed wrong.
    int moved = 0;
    const cv::Rect image(0, 0, frameSize.width, frameSize.height);
    std::vector<int> label(n, -1);
    std::vector<size_t> component;
    std::vector<size_t> stack;
    for (size_t seed = 0; seed < n; ++seed) {
        if (step[seed] == 0 || label[seed] >= 0) {
            continue;
        }
        component.clear();
        stack.assign(1, seed);
        label[seed] = static_cast<int>(seed);
        int firstCol = model.cols;
        int lastCol = -1;
        while (!stack.empty()) {
            const size_t i = stack.back();
            stack.pop_back();
            component.push_back(i);
            const int r = static_cast<int>(i) / model.cols;
            const int c = static_cast<int>(i) % model.cols;
            firstCol = std::min(firstCol, c);
            lastCol = std::max(lastCol, c);
            const int nr[4] = {r - 1, r + 1, r, r};
            const int nc[4] = {c, c, c - 1, c + 1};
            for (int k = 0; k < 4; ++k) {
                if (nr[k] < 0 || nr[k] >= model.rows || nc[k] < 0 || nc[k] >= model.cols) {
                    continue;
                }
                const auto j = static_cast<size_t>(nr[k] * model.cols + nc[k]);
                if (step[j] == step[seed] && label[j] < 0) {
                    label[j] = static_cast<int>(seed);
                    stack.push_back(j);
                }
            }
        }
        if (lastCol - firstCol < 1 || component.size() < 4) {
            continue;
        }
        for (size_t i : component) {
            if (image.contains(cv::Point(cvRound(expected[i].x), cvRound(expected[i].y)))) {
                model.dots[i].ref = expected[i];
                ++moved;
            }
        }
    }
    return moved;
}

float referencesOnRig(const LatticeModel& model, const RigCalibration& original, cv::Size frameSize)
{
    const auto projection = projectRig(original, frameSize, model);
    if (!projection) {
        return 0.0F;
    }
    const RigCalibration& rig = projection->rig;
    const BeamOffset offset = findBeamOffset(model, *projection, false);
    if (!(offset.error < 0.5F * model.colSpacing)) {
        return 0.0F;
    }
    struct Seen {
        cv::Point2f off;
        float gap;
        float weight;
    };
    std::vector<Seen> seen;
    for (int r = 0; r < model.rows; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            const DotModel& dot = model.dots[static_cast<size_t>(r * model.cols + c)];
            const int br = r + offset.dr;
            const int bc = c + offset.dc;
            if (!dot.valid || br < 0 || br >= rig.rows || bc < 0 || bc >= rig.cols) {
                continue;
            }
            const int nr = br + 1 < rig.rows ? br + 1 : br - 1;
            const cv::Point2f p = projection->projected[static_cast<size_t>(br * rig.cols + bc)];
            const cv::Point2f q = projection->projected[static_cast<size_t>(nr * rig.cols + bc)];
            if (p.x < -1e5F || q.x < -1e5F) {
                continue;
            }
            seen.push_back({dot.ref - p, length(q - p), dot.detectRate});
        }
    }
    if (seen.size() < 9) {
        return 0.0F;
    }
    // reference - projection = the mounting's error and the frames' mean
    // pose, a translation, grown from none on the dots within half a row
    // gap of it: a lattice one or more whole rows off its beams is not
    // moved onto them (the median offset would), and no linear terms (a
    // field that stretches with the rows would take a lattice a row or two
    // off for one on its beams).
    cv::Point2f shift(0.0F, 0.0F);
    const auto residual = [&](const Seen& d) { return length(d.off - shift); };
    for (int iteration = 0; iteration < 3; ++iteration) {
        cv::Point2f sum(0.0F, 0.0F);
        float weight = 0.0F;
        for (const Seen& d : seen) {
            if (residual(d) < 0.5F * d.gap) {
                sum += d.weight * d.off;
                weight += d.weight;
            }
        }
        if (weight <= 0.0F) {
            break;
        }
        shift = sum * (1.0F / weight);
    }
    float on = 0.0F;
    for (const Seen& d : seen) {
        on += residual(d) < 0.3F * d.gap ? d.weight : 0.0F;
    }
    return on;
}

Expected<std::vector<cv::Point2f>> rigGroundPoints(const RigCalibration& rig, cv::Size frameSize)
{
    auto projection = projectRig(rig, frameSize, LatticeModel{});
    if (!projection) {
        return projection.status();
    }
    return std::move(projection->projected);
}

Status applyRigCalibration(LatticeModel& model, const RigCalibration& original, cv::Size frameSize)
{
    auto projection = projectRig(original, frameSize, model);
    if (!projection) {
        return projection.status();
    }
    const RigCalibration& rig = projection->rig;
    const BeamOffset offset = findBeamOffset(model, *projection, false);
    const float bestError = offset.error;
    const int bestDr = offset.dr;
    const int bestDc = offset.dc;
    if (!(bestError < 0.5F * model.colSpacing)) {
        if (!(bestError < std::numeric_limits<float>::max())) {
            return Status::error("rig calibration does not match the observed dot pattern (no valid dot to compare)");
        }
        return Status::error("rig calibration does not match the observed dot pattern (median error " +
                             std::to_string(bestError) + " px)");
    }
    for (int r = 0; r < model.rows; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            DotModel& dot = model.dots[static_cast<size_t>(r * model.cols + c)];
            const cv::Vec3d& d = rig.beamDirections[static_cast<size_t>((r + bestDr) * rig.cols + c + bestDc)];
            if (!beamTables(rig, d, dot)) {
                dot.valid = false;
            }
        }
    }
    model.metric = true;
    updateAcrossNoise(model);
    return Status::ok();
}

float expectedDots(const LatticeModel& model)
{
    float sum = 0.0F;
    for (const DotModel& dot : model.dots) {
        sum += dot.valid ? dot.detectRate : 0.0F;
    }
    return sum;
}

float heightFromShift(const DotModel& dot, float shift, bool metric)
{
    if (!metric || dot.shiftTable.empty()) {
        return shift / std::max(dot.rowSpacing, 0.1F);
    }
    return interpolate(dot.shiftTable, dot.heightTable, shift, dot.groundIndex);
}

float rangeFromShift(const DotModel& dot, float shift)
{
    if (dot.shiftTable.empty()) {
        return std::numeric_limits<float>::quiet_NaN();
    }
    return interpolate(dot.shiftTable, dot.rangeTable, shift, dot.groundIndex);
}

void buildColumnPaths(LatticeModel& model, float marginPx)
{
    model.columns.assign(static_cast<size_t>(model.cols), ColumnPath{});
    for (int c = 0; c < model.cols; ++c) {
        ColumnPath& path = model.columns[static_cast<size_t>(c)];
        std::vector<std::pair<float, int>> byY;
        for (int r = 0; r < model.rows; ++r) {
            const DotModel& dot = model.dots[static_cast<size_t>(r * model.cols + c)];
            if (dot.valid) {
                byY.emplace_back(dot.ref.y, r);
            }
        }
        std::sort(byY.begin(), byY.end());
        if (byY.size() < 2) {
            continue;
        }
        std::vector<cv::Point2f> nodes;
        for (const auto& [y, r] : byY) {
            path.rows.push_back(r);
            path.rowT.push_back(y);
            nodes.push_back(model.dots[static_cast<size_t>(r * model.cols + c)].ref);
        }
        for (size_t k = 0; k < nodes.size(); ++k) {
            const size_t lo = k == 0 ? 0 : k - 1;
            const size_t hi = std::min(nodes.size() - 1, k + 1);
            path.rowGap.push_back(std::max(0.5F, (nodes[hi].y - nodes[lo].y) / static_cast<float>(hi - lo)));
        }
        // Straight extensions beyond both ends, along the end segments.
        const cv::Point2f headDir = unit(nodes[0] - nodes[1]);
        const cv::Point2f tailDir = unit(nodes.back() - nodes[nodes.size() - 2]);
        const cv::Point2f head = nodes.front() + headDir * (marginPx / std::max(0.3F, std::abs(headDir.y)));
        const cv::Point2f tail = nodes.back() + tailDir * (marginPx / std::max(0.3F, std::abs(tailDir.y)));
        std::vector<cv::Point2f> poly{head};
        poly.insert(poly.end(), nodes.begin(), nodes.end());
        poly.push_back(tail);
        path.yStart = cvCeil(poly.front().y);
        const int yEnd = cvFloor(poly.back().y);
        size_t seg = 0;
        for (int y = path.yStart; y <= yEnd; ++y) {
            while (seg + 2 < poly.size() && poly[seg + 1].y < static_cast<float>(y)) {
                ++seg;
            }
            const cv::Point2f a = poly[seg];
            const cv::Point2f b = poly[seg + 1];
            const float f = std::abs(b.y - a.y) > 1e-4F ? (static_cast<float>(y) - a.y) / (b.y - a.y) : 0.0F;
            path.x.push_back(a.x + std::clamp(f, 0.0F, 1.0F) * (b.x - a.x));
        }
    }
    // Band and sub-pixel centroid (two pixels beside the band's best) either side.
    const int reach = static_cast<int>(std::ceil(model.bandHalf)) + 2;
    int minX = std::numeric_limits<int>::max();
    int maxX = std::numeric_limits<int>::min();
    int minY = minX;
    int maxY = maxX;
    for (ColumnPath& path : model.columns) {
        if (path.x.empty()) {
            continue;
        }
        const auto [lo, hi] = std::minmax_element(path.x.begin(), path.x.end());
        path.xMin = *lo;
        path.xMax = *hi;
        minX = std::min(minX, cvFloor(*lo) - reach);
        maxX = std::max(maxX, cvCeil(*hi) + reach);
        minY = std::min(minY, path.yStart);
        maxY = std::max(maxY, path.yStart + static_cast<int>(path.x.size()) - 1);
    }
    model.pathBox = minX <= maxX ? cv::Rect(minX, minY, maxX - minX + 1, maxY - minY + 1) : cv::Rect();
}

namespace {

cv::Rect dotBox(const LatticeModel& model, int rowLimit, cv::Point2f margin, cv::Size image)
{
    // Min/max by hand: cv::Rect's union ignores the zero-size rects of single points.
    float minX = std::numeric_limits<float>::max();
    float minY = minX;
    float maxX = -minX;
    float maxY = -minX;
    for (size_t i = 0; i < model.dots.size(); ++i) {
        const DotModel& dot = model.dots[i];
        if (!dot.valid || static_cast<int>(i) / model.cols >= rowLimit) {
            continue;
        }
        minX = std::min(minX, dot.ref.x);
        minY = std::min(minY, dot.ref.y);
        maxX = std::max(maxX, dot.ref.x);
        maxY = std::max(maxY, dot.ref.y);
    }
    if (minX > maxX) {
        return {};
    }
    const cv::Rect grown(cvFloor(minX - margin.x), cvFloor(minY - margin.y), cvCeil(maxX - minX + 2 * margin.x),
                         cvCeil(maxY - minY + 2 * margin.y));
    return grown & cv::Rect(0, 0, image.width, image.height);
}

}  // namespace

float deformationChange(const LatticeModel& model, const cv::Matx22f& a, const cv::Matx22f& b)
{
    const cv::Rect& box = model.patternBox;
    const auto x0 = static_cast<float>(box.x);
    const auto y0 = static_cast<float>(box.y);
    const auto x1 = static_cast<float>(box.x + box.width);
    const auto y1 = static_cast<float>(box.y + box.height);
    float largest = 0.0F;
    for (const cv::Point2f corner : {cv::Point2f(x0, y0), cv::Point2f(x1, y0), cv::Point2f(x0, y1), cv::Point2f(x1, y1)}) {
        const cv::Point2f d = (a - b) * (corner - model.deformOrigin);
        largest = std::max(largest, std::hypot(d.x, d.y));
    }
    return largest;
}

void buildMotionReferences(LatticeModel& model, const cv::Mat& referenceBgr, cv::Point2f referenceMotion)
{
    cv::Point2f weighted(0.0F, 0.0F);
    float total = 0.0F;
    for (size_t i = 0; i < model.dots.size(); ++i) {
        if (model.dots[i].valid) {
            const float w = motionFitWeight(model, i);
            weighted += w * model.dots[i].ref;
            total += w;
        }
    }
    model.deformOrigin = total > 0.0F ? weighted * (1.0F / total) : cv::Point2f(0.0F, 0.0F);
    const float margin = std::max(8.0F, 2.0F * model.colSpacing);
    model.patternBox = dotBox(model, model.rows, cv::Point2f(margin, margin), referenceBgr.size());
    // MeanShift looks at the near half only: obstacles enter from the far end,
    // and the dots they remove or move must not drag the window.
    // Vertically the margin only covers vibration, so the far rows stay out.
    model.nearBox = dotBox(model, std::max(3, (model.rows + 1) / 2), cv::Point2f(margin, model.maxMotionStep + 1.0F),
                           referenceBgr.size());
    const cv::Rect grown = model.nearBox;
    const auto centroid = scoreCentroid(referenceBgr, model, grown + cv::Point(cvRound(referenceMotion.x), cvRound(referenceMotion.y)));
    model.meanShiftRef = centroid.value_or(cv::Point2f(0.0F, 0.0F)) - referenceMotion;
    // Phase correlation wants an even, DFT-friendly patch size.
    cv::Rect phaseBox = model.patternBox;
    phaseBox.width = cv::getOptimalDFTSize(phaseBox.width);
    phaseBox.height = cv::getOptimalDFTSize(phaseBox.height);
    phaseBox &= cv::Rect(0, 0, referenceBgr.cols, referenceBgr.rows);
    model.phaseOffset = referenceMotion;
    model.phaseBox = phaseBox;
    model.phaseRef.release();
    model.phaseWindow.release();
    if (phaseBox.width < 2 || phaseBox.height < 2) {
        // A lattice whose valid dots lie (almost) outside the frame has no
        // patch to correlate; the detector then uses its other motion
        // estimates (and the calibration's checks refuse such a lattice).
        return;
    }
    model.phaseRef = scoreImage(referenceBgr(phaseBox), model.scorer);
    cv::createHanningWindow(model.phaseWindow, model.phaseRef.size(), CV_32F);
}

}  // namespace activelight::vision
