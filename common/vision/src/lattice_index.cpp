// Assigns (row, column) identities to detected laser spots by walking the
// nearest-neighbour lattice from a central seed.
#include "activelight/vision/lattice.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

namespace activelight::vision {

namespace {

constexpr float kPi = 3.14159265F;

float norm(cv::Point2f v)
{
    return std::hypot(v.x, v.y);
}

// Angle of v folded into [0, pi).
float foldedAngle(cv::Point2f v)
{
    float a = std::atan2(v.y, v.x);
    if (a < 0.0F) {
        a += kPi;
    }
    return a >= kPi ? a - kPi : a;
}

std::vector<int> nearest(std::span<const cv::Point2f> pts, size_t i, size_t k)
{
    std::vector<int> idx(pts.size());
    std::iota(idx.begin(), idx.end(), 0);
    idx.erase(idx.begin() + static_cast<long>(i));
    const size_t m = std::min(k, idx.size());
    std::partial_sort(idx.begin(), idx.begin() + static_cast<long>(m), idx.end(), [&](int a, int b) {
        return norm(pts[static_cast<size_t>(a)] - pts[i]) < norm(pts[static_cast<size_t>(b)] - pts[i]);
    });
    idx.resize(m);
    return idx;
}

int modeBin(const std::vector<float>& hist)
{
    const int bins = static_cast<int>(hist.size());
    auto smoothed = [&](int b) {
        return hist[static_cast<size_t>((b + bins - 1) % bins)] + hist[static_cast<size_t>(b)] +
               hist[static_cast<size_t>((b + 1) % bins)];
    };
    int best = 0;
    for (int b = 1; b < bins; ++b) {
        if (smoothed(b) > smoothed(best)) {
            best = b;
        }
    }
    return smoothed(best) > 0.0F ? best : -1;
}

// The two lattice directions (folded angles): each spot votes with its
// nearest neighbour's direction, and with the nearest neighbour at least 30
// degrees away from that one.
bool principalAngles(std::span<const cv::Point2f> pts, float& first, float& second)
{
    constexpr int kBins = 90;
    constexpr float kApart = 30.0F * kPi / 180.0F;
    std::vector<float> histFirst(kBins, 0.0F);
    std::vector<float> histSecond(kBins, 0.0F);
    auto bin = [&](float a) { return static_cast<size_t>(std::min(kBins - 1, static_cast<int>(a / kPi * kBins))); };
    auto apart = [&](float a, float b) { const float d = std::abs(a - b); return std::min(d, kPi - d); };
    const size_t step = std::max<size_t>(1, pts.size() / 150);
    for (size_t i = 0; i < pts.size(); i += step) {
        const auto near = nearest(pts, i, 8);
        if (near.empty()) {
            continue;
        }
        const float a1 = foldedAngle(pts[static_cast<size_t>(near[0])] - pts[i]);
        histFirst[bin(a1)] += 1.0F;
        for (size_t k = 1; k < near.size(); ++k) {
            const float a2 = foldedAngle(pts[static_cast<size_t>(near[k])] - pts[i]);
            if (apart(a1, a2) > kApart) {
                histSecond[bin(a2)] += 1.0F;
                break;
            }
        }
    }
    const int best = modeBin(histFirst);
    if (best < 0) {
        return false;
    }
    first = (static_cast<float>(best) + 0.5F) * kPi / kBins;
    for (int b = 0; b < kBins; ++b) {
        if (apart((static_cast<float>(b) + 0.5F) * kPi / kBins, first) <= kApart) {
            histSecond[static_cast<size_t>(b)] = 0.0F;
        }
    }
    const int runner = modeBin(histSecond);
    if (runner < 0) {
        return false;
    }
    second = (static_cast<float>(runner) + 0.5F) * kPi / kBins;
    return true;
}

// Step vector from spot i along a folded angle: the nearest neighbour within 20 degrees.
std::optional<cv::Point2f> stepAlong(std::span<const cv::Point2f> pts, size_t i, float angle)
{
    for (int j : nearest(pts, i, 8)) {
        const cv::Point2f d = pts[static_cast<size_t>(j)] - pts[i];
        float diff = std::abs(foldedAngle(d) - angle);
        diff = std::min(diff, kPi - diff);
        if (diff < 20.0F * kPi / 180.0F) {
            return d;
        }
    }
    return std::nullopt;
}

struct Node {
    int a = 0;
    int b = 0;
    cv::Point2f stepA;
    cv::Point2f stepB;
};

}  // namespace

Expected<LatticeIndex> indexLattice(std::span<const cv::Point2f> spots, int maxRows, int maxCols)
{
    if (maxRows < 2 || maxCols < 2) {
        return Status::error("lattice: rows and cols must be at least 2");
    }
    if (spots.size() < 9) {
        return Status::error("lattice: only " + std::to_string(spots.size()) +
                             " laser spots found; the reference frames must show the dot pattern");
    }
    float angleA = 0.0F;
    float angleB = 0.0F;
    if (!principalAngles(spots, angleA, angleB)) {
        return Status::error("lattice: the laser spots do not form a two-directional lattice");
    }
    // Seed: the spot nearest the median position, with neighbours along both directions.
    std::vector<float> xs;
    std::vector<float> ys;
    for (const auto& p : spots) {
        xs.push_back(p.x);
        ys.push_back(p.y);
    }
    std::nth_element(xs.begin(), xs.begin() + static_cast<long>(xs.size() / 2), xs.end());
    std::nth_element(ys.begin(), ys.begin() + static_cast<long>(ys.size() / 2), ys.end());
    const cv::Point2f middle(xs[xs.size() / 2], ys[ys.size() / 2]);
    std::vector<size_t> order(spots.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](size_t l, size_t r) { return norm(spots[l] - middle) < norm(spots[r] - middle); });
    std::optional<size_t> seed;
    cv::Point2f seedA;
    cv::Point2f seedB;
    for (size_t k = 0; k < std::min<size_t>(order.size(), 30) && !seed; ++k) {
        const auto sa = stepAlong(spots, order[k], angleA);
        const auto sb = stepAlong(spots, order[k], angleB);
        if (sa && sb) {
            seed = order[k];
            seedA = *sa;
            seedB = *sb;
        }
    }
    if (!seed) {
        return Status::error("lattice: no spot with neighbours along both lattice directions");
    }

    // Breadth-first walk; cells keyed on (a, b) offsets from the seed.
    const int span = 2 * std::max(maxRows, maxCols) + 1;
    const int origin = span / 2;
    std::vector<int> cell(static_cast<size_t>(span * span), -1);
    std::vector<int> owner(spots.size(), 0);
    auto cellAt = [&](int a, int b) -> int& {
        return cell[static_cast<size_t>((b + origin) * span + (a + origin))];
    };
    std::deque<std::pair<size_t, Node>> queue;
    cellAt(0, 0) = static_cast<int>(*seed);
    owner[*seed] = 1;
    queue.emplace_back(*seed, Node{0, 0, seedA, seedB});
    while (!queue.empty()) {
        const auto [i, node] = queue.front();
        queue.pop_front();
        for (int dir = 0; dir < 4; ++dir) {
            const bool alongA = dir < 2;
            const float sign = (dir % 2 == 0) ? 1.0F : -1.0F;
            const cv::Point2f step = (alongA ? node.stepA : node.stepB) * sign;
            for (int multiple = 1; multiple <= 2; ++multiple) {
                const int na = node.a + (alongA ? static_cast<int>(sign) * multiple : 0);
                const int nb = node.b + (alongA ? 0 : static_cast<int>(sign) * multiple);
                if (std::abs(na) > origin || std::abs(nb) > origin || cellAt(na, nb) >= 0) {
                    break;
                }
                const cv::Point2f predicted = spots[i] + step * static_cast<float>(multiple);
                const float tolerance = 0.3F * norm(step) * (multiple == 1 ? 1.0F : 1.3F);
                int bestJ = -1;
                float bestD = tolerance;
                for (size_t j = 0; j < spots.size(); ++j) {
                    const float d = norm(spots[j] - predicted);
                    if (owner[j] == 0 && d < bestD) {
                        bestD = d;
                        bestJ = static_cast<int>(j);
                    }
                }
                if (bestJ < 0) {
                    continue;
                }
                const auto j = static_cast<size_t>(bestJ);
                owner[j] = 1;
                cellAt(na, nb) = bestJ;
                Node next{na, nb, node.stepA, node.stepB};
                const cv::Point2f actual = (spots[j] - spots[i]) * (sign / static_cast<float>(multiple));
                (alongA ? next.stepA : next.stepB) = actual;
                queue.emplace_back(j, next);
                break;
            }
        }
    }

    // Orientation: the row axis is the more vertical one; rows grow upwards
    // (away from the rover), columns grow to the right.
    const bool aIsRow = std::abs(seedA.y) / norm(seedA) > std::abs(seedB.y) / norm(seedB);
    const cv::Point2f rowStep = aIsRow ? seedA : seedB;
    const cv::Point2f colStep = aIsRow ? seedB : seedA;
    const int rowSign = rowStep.y < 0.0F ? 1 : -1;
    const int colSign = colStep.x > 0.0F ? 1 : -1;
    int minR = origin;
    int maxR = -origin;
    int minC = origin;
    int maxC = -origin;
    std::vector<std::tuple<int, int, int>> assigned;
    for (int b = -origin; b <= origin; ++b) {
        for (int a = -origin; a <= origin; ++a) {
            if (cellAt(a, b) < 0) {
                continue;
            }
            const int r = rowSign * (aIsRow ? a : b);
            const int c = colSign * (aIsRow ? b : a);
            assigned.emplace_back(r, c, cellAt(a, b));
            minR = std::min(minR, r);
            maxR = std::max(maxR, r);
            minC = std::min(minC, c);
            maxC = std::max(maxC, c);
        }
    }
    // More cells than the pattern has means stray spots joined the walk: keep
    // the window of the pattern's size holding the most spots.
    auto bestWindow = [&](bool rows, int lo, int hi, int size) {
        int best = lo;
        size_t bestCount = 0;
        for (int start = lo; start + size - 1 <= std::max(hi, lo + size - 1); ++start) {
            const size_t count = static_cast<size_t>(std::count_if(assigned.begin(), assigned.end(), [&](const auto& t) {
                const int v = rows ? std::get<0>(t) : std::get<1>(t);
                return v >= start && v < start + size;
            }));
            if (count > bestCount) {
                bestCount = count;
                best = start;
            }
        }
        return best;
    };
    LatticeIndex index;
    index.rows = std::min(maxRows, maxR - minR + 1);
    index.cols = std::min(maxCols, maxC - minC + 1);
    const int r0 = maxR - minR + 1 > maxRows ? bestWindow(true, minR, maxR, maxRows) : minR;
    const int c0 = maxC - minC + 1 > maxCols ? bestWindow(false, minC, maxC, maxCols) : minC;
    index.position.assign(static_cast<size_t>(index.rows * index.cols), cv::Point2f(0, 0));
    index.found.assign(index.position.size(), 0);
    for (const auto& [r, c, j] : assigned) {
        const int rr = r - r0;
        const int cc = c - c0;
        if (rr >= 0 && rr < index.rows && cc >= 0 && cc < index.cols) {
            const auto k = static_cast<size_t>(rr * index.cols + cc);
            index.position[k] = spots[static_cast<size_t>(j)];
            index.found[k] = 1;
        }
    }
    return index;
}

}  // namespace activelight::vision
