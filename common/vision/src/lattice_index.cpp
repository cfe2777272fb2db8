// Assigns (row, column) identities to detected laser spots by walking the
// nearest-neighbour lattice from a central seed.
#include "activelight/vision/lattice.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <tuple>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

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

namespace {

// How close (in rows) the geometry's offset of a link must come to the
// frames' vote for the link to change.
constexpr float kLinkTolerance = 0.35F;

struct LabelledSpot {
    int r = 0;
    int c = 0;
    cv::Point2f p;
};

std::vector<LabelledSpot> labelledSpots(const LatticeIndex& index)
{
    std::vector<LabelledSpot> out;
    for (int r = 0; r < index.rows; ++r) {
        for (int c = 0; c < index.cols; ++c) {
            const auto k = static_cast<size_t>(r * index.cols + c);
            if (k < index.found.size() && index.found[k] != 0) {
                out.push_back({r, c, index.position[k]});
            }
        }
    }
    return out;
}

// The translation from `from` to `to` that most spot pairs agree on (a 1 px
// histogram of the pair displacements within `reach`, the densest 3x3 cell
// refined by the mean of its pairs). Perspective makes the lattice's spacing
// change across the image, so only the true shift lines up every spot.
std::optional<cv::Point2f> voteShift(const std::vector<LabelledSpot>& from, const std::vector<LabelledSpot>& to, float reach)
{
    const int half = std::max(2, static_cast<int>(std::ceil(reach)));
    const int side = 2 * half + 1;
    std::vector<int> hist(static_cast<size_t>(side * side), 0);
    for (const LabelledSpot& a : from) {
        for (const LabelledSpot& b : to) {
            const cv::Point2f d = b.p - a.p;
            const int x = static_cast<int>(std::lround(d.x)) + half;
            const int y = static_cast<int>(std::lround(d.y)) + half;
            if (x >= 0 && x < side && y >= 0 && y < side) {
                ++hist[static_cast<size_t>(y * side + x)];
            }
        }
    }
    int best = -1;
    int bestX = 0;
    int bestY = 0;
    for (int y = 1; y + 1 < side; ++y) {
        for (int x = 1; x + 1 < side; ++x) {
            int sum = 0;
            for (int dy = -1; dy <= 1; ++dy) {
                for (int dx = -1; dx <= 1; ++dx) {
                    sum += hist[static_cast<size_t>((y + dy) * side + x + dx)];
                }
            }
            if (sum > best) {
                best = sum;
                bestX = x;
                bestY = y;
            }
        }
    }
    if (best <= 0) {
        return std::nullopt;
    }
    const cv::Point2f centre(static_cast<float>(bestX - half), static_cast<float>(bestY - half));
    cv::Point2f sum(0.0F, 0.0F);
    int n = 0;
    for (const LabelledSpot& a : from) {
        for (const LabelledSpot& b : to) {
            const cv::Point2f d = b.p - a.p;
            if (std::abs(d.x - centre.x) <= 1.5F && std::abs(d.y - centre.y) <= 1.5F) {
                sum += d;
                ++n;
            }
        }
    }
    return n > 0 ? sum * (1.0F / static_cast<float>(n)) : centre;
}

}  // namespace

int voteLatticeIdentities(LatticeIndex& base, std::span<const LatticeIndex> others, int maxRows, int maxCols,
                          const LatticeLinks* geometry)
{
    const std::vector<LabelledSpot> spots = labelledSpots(base);
    if (spots.size() < 9 || others.empty()) {
        return 0;
    }
    const int rows = base.rows;
    const int cols = base.cols;
    const auto n = static_cast<size_t>(rows * cols);
    // Each spot's gate: a third of the distance to its nearest neighbour (a
    // spot of the other frame nearer than that is the same beam's).
    std::vector<float> gate(spots.size(), std::numeric_limits<float>::max());
    for (size_t i = 0; i < spots.size(); ++i) {
        for (size_t j = 0; j < spots.size(); ++j) {
            if (i != j) {
                gate[i] = std::min(gate[i], norm(spots[j].p - spots[i].p));
            }
        }
    }
    std::vector<float> spacing = gate;
    std::nth_element(spacing.begin(), spacing.begin() + static_cast<long>(spacing.size() / 2), spacing.end());
    const float reach = 3.0F * spacing[spacing.size() / 2];
    for (float& g : gate) {
        g /= 3.0F;
    }
    std::vector<int> at(n, -1);
    for (size_t i = 0; i < spots.size(); ++i) {
        at[static_cast<size_t>(spots[i].r * cols + spots[i].c)] = static_cast<int>(i);
    }
    // Per dot and direction (0: to the right, 1: above) the offsets voted.
    std::vector<std::map<int, int>> votes(2 * n);
    for (size_t k = 0; k < n; ++k) {
        votes[2 * k][0] = 1;
        votes[2 * k + 1][0] = 1;
    }
    std::vector<const LabelledSpot*> match(spots.size());
    for (const LatticeIndex& other : others) {
        const std::vector<LabelledSpot> theirs = labelledSpots(other);
        if (2 * theirs.size() < spots.size()) {
            continue;
        }
        const auto shift = voteShift(spots, theirs, reach);
        if (!shift) {
            continue;
        }
        size_t matched = 0;
        for (size_t i = 0; i < spots.size(); ++i) {
            const cv::Point2f p = spots[i].p + *shift;
            float bestD = gate[i];
            match[i] = nullptr;
            for (const LabelledSpot& b : theirs) {
                const float d = norm(b.p - p);
                if (d < bestD) {
                    bestD = d;
                    match[i] = &b;
                }
            }
            matched += match[i] != nullptr ? 1 : 0;
        }
        // A frame that lines up with fewer than half the spots is aligned
        // wrong or shows another part of the pattern: no vote.
        if (2 * matched < spots.size()) {
            continue;
        }
        for (int r = 0; r < rows; ++r) {
            for (int c = 0; c < cols; ++c) {
                const int a = at[static_cast<size_t>(r * cols + c)];
                if (a < 0 || match[static_cast<size_t>(a)] == nullptr) {
                    continue;
                }
                const LabelledSpot& ma = *match[static_cast<size_t>(a)];
                const int right = c + 1 < cols ? at[static_cast<size_t>(r * cols + c + 1)] : -1;
                if (right >= 0 && match[static_cast<size_t>(right)] != nullptr &&
                    match[static_cast<size_t>(right)]->c - ma.c == 1) {
                    ++votes[static_cast<size_t>(2 * (r * cols + c))][match[static_cast<size_t>(right)]->r - ma.r];
                }
                const int up = r + 1 < rows ? at[static_cast<size_t>((r + 1) * cols + c)] : -1;
                if (up >= 0 && match[static_cast<size_t>(up)] != nullptr && match[static_cast<size_t>(up)]->c == ma.c) {
                    ++votes[static_cast<size_t>(2 * (r * cols + c) + 1)][match[static_cast<size_t>(up)]->r - ma.r - 1];
                }
            }
        }
    }
    // Each link's offset and how strongly the frames agree on it (votes for
    // it minus votes for anything else); a link the geometry contradicts is
    // not used.
    std::vector<int> offset(2 * n, 0);
    std::vector<int> agreement(2 * n, std::numeric_limits<int>::min());
    for (size_t l = 0; l < 2 * n; ++l) {
        int total = 0;
        int most = 0;
        int winner = 0;
        for (const auto& [o, count] : votes[l]) {
            total += count;
            if (count > most || (count == most && o == 0)) {
                most = count;
                winner = o;
            }
        }
        if (geometry != nullptr) {
            const std::vector<float>& g = l % 2 == 0 ? geometry->across : geometry->along;
            const size_t k = l / 2;
            const float shown = k < g.size() ? g[k] : std::numeric_limits<float>::quiet_NaN();
            if (winner != 0 && !(std::abs(shown - static_cast<float>(winner)) < kLinkTolerance)) {
                continue;
            }
        }
        offset[l] = winner;
        agreement[l] = 2 * most - total;
    }
    // Indexed again from the best agreed links: a spanning tree grown from
    // the spot whose links agree best, always along the best agreed link
    // left (Prim), summing the links' offsets.
    std::vector<int> shiftOf(n, 0);
    std::vector<std::uint8_t> done(n, 0);
    std::vector<std::tuple<int, int, int>> heap;  // agreement, from dot, link (2 * dot + direction, negative: reversed)
    const auto linksOf = [&](int k) {
        const int r = k / cols;
        const int c = k % cols;
        std::vector<std::pair<int, int>> out;  // neighbour dot, link code
        if (c + 1 < cols) {
            out.emplace_back(k + 1, 2 * k);
        }
        if (r + 1 < rows) {
            out.emplace_back(k + cols, 2 * k + 1);
        }
        if (c > 0) {
            out.emplace_back(k - 1, -(2 * (k - 1)) - 1);
        }
        if (r > 0) {
            out.emplace_back(k - cols, -(2 * (k - cols) + 1) - 1);
        }
        return out;
    };
    int changed = 0;
    for (;;) {
        // Seed: the unreached spot with the best agreed links.
        int seed = -1;
        long bestSum = std::numeric_limits<long>::min();
        for (size_t k = 0; k < n; ++k) {
            if (at[k] < 0 || done[k] != 0) {
                continue;
            }
            long sum = 0;
            for (const auto& [nb, code] : linksOf(static_cast<int>(k))) {
                const int l = code >= 0 ? code : -code - 1;
                if (at[static_cast<size_t>(nb)] >= 0 && agreement[static_cast<size_t>(l)] > std::numeric_limits<int>::min()) {
                    sum += agreement[static_cast<size_t>(l)];
                }
            }
            if (sum > bestSum) {
                bestSum = sum;
                seed = static_cast<int>(k);
            }
        }
        if (seed < 0) {
            break;
        }
        done[static_cast<size_t>(seed)] = 1;
        const auto push = [&](int k) {
            for (const auto& [nb, code] : linksOf(k)) {
                const int l = code >= 0 ? code : -code - 1;
                if (at[static_cast<size_t>(nb)] >= 0 && done[static_cast<size_t>(nb)] == 0 &&
                    agreement[static_cast<size_t>(l)] > std::numeric_limits<int>::min()) {
                    heap.emplace_back(agreement[static_cast<size_t>(l)], k, code);
                    std::push_heap(heap.begin(), heap.end());
                }
            }
        };
        push(seed);
        while (!heap.empty()) {
            std::pop_heap(heap.begin(), heap.end());
            const auto [score, from, code] = heap.back();
            heap.pop_back();
            const int l = code >= 0 ? code : -code - 1;
            const int k = l / 2;
            const int to = code >= 0 ? (l % 2 == 0 ? k + 1 : k + cols) : k;
            if (done[static_cast<size_t>(to)] != 0) {
                continue;
            }
            done[static_cast<size_t>(to)] = 1;
            shiftOf[static_cast<size_t>(to)] =
                shiftOf[static_cast<size_t>(from)] + (code >= 0 ? offset[static_cast<size_t>(l)] : -offset[static_cast<size_t>(l)]);
            push(to);
        }
    }
    for (const LabelledSpot& q : spots) {
        changed += shiftOf[static_cast<size_t>(q.r * cols + q.c)] != 0 ? 1 : 0;
    }
    // The offset most spots share stays (the lattice's whole offset is the
    // rig's to tell).
    std::map<int, int> share;
    for (const LabelledSpot& q : spots) {
        ++share[shiftOf[static_cast<size_t>(q.r * cols + q.c)]];
    }
    int common = 0;
    int most = -1;
    for (const auto& [o, count] : share) {
        if (count > most) {
            most = count;
            common = o;
        }
    }
    changed = 0;
    std::vector<LabelledSpot> placed;
    int minR = std::numeric_limits<int>::max();
    int maxR = std::numeric_limits<int>::min();
    for (const LabelledSpot& q : spots) {
        const int d = shiftOf[static_cast<size_t>(q.r * cols + q.c)] - common;
        changed += d != 0 ? 1 : 0;
        placed.push_back({q.r + d, q.c, q.p});
        minR = std::min(minR, placed.back().r);
        maxR = std::max(maxR, placed.back().r);
    }
    if (changed == 0) {
        return 0;
    }
    // More rows than the pattern has: the window holding most spots.
    int r0 = minR;
    if (maxR - minR + 1 > maxRows) {
        long bestCount = -1;
        for (int start = minR; start + maxRows - 1 <= maxR; ++start) {
            const long count = std::count_if(placed.begin(), placed.end(),
                                             [&](const LabelledSpot& q) { return q.r >= start && q.r < start + maxRows; });
            if (count > bestCount) {
                bestCount = count;
                r0 = start;
            }
        }
    }
    LatticeIndex out;
    out.rows = std::min(maxRows, maxR - minR + 1);
    out.cols = std::min(maxCols, cols);
    out.position.assign(static_cast<size_t>(out.rows * out.cols), cv::Point2f(0.0F, 0.0F));
    out.found.assign(out.position.size(), 0);
    // Two spots relabelled onto one identity: neither is kept (which one is
    // the beam's is not known).
    std::vector<int> count(out.position.size(), 0);
    for (const LabelledSpot& q : placed) {
        const int r = q.r - r0;
        if (r >= 0 && r < out.rows && q.c < out.cols) {
            const auto k = static_cast<size_t>(r * out.cols + q.c);
            out.position[k] = q.p;
            ++count[k];
        }
    }
    for (size_t k = 0; k < count.size(); ++k) {
        out.found[k] = count[k] == 1 ? 1 : 0;
    }
    base = std::move(out);
    return changed;
}

}  // namespace activelight::vision
