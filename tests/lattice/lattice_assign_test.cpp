// The ordered assignment of a column's peaks to its rows: the closed form of
// each row (a prefix minimum over the peaks' skip costs) against the chain of
// cells, and the assignment itself on hand-made and random columns.
#include "lattice_assign.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

size_t padded(size_t count) { return (count + 3) / 4 * 4; }

// A row of options (skipping the row, or a match) and skip costs as the
// matcher makes them: costs that grow along the row, a few cheap matches.
struct RandomRow {
    std::vector<float> option;
    std::vector<std::uint8_t> optionMove;
    std::vector<float> skipPeak;
    std::vector<float> prefix;
};

RandomRow randomRow(std::mt19937& rng, size_t count)
{
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    RandomRow r;
    const size_t n = padded(count);
    r.option.assign(n, 0.0F);
    r.optionMove.assign(n, 0);
    r.skipPeak.assign(n, 0.0F);
    r.prefix.assign(n, 0.0F);
    float base = 5.0F * unit(rng);
    for (size_t j = 0; j < count; ++j) {
        base += 0.6F * unit(rng);
        r.option[j] = base + 2.0F * unit(rng);
        if (unit(rng) < 0.3F) {
            r.option[j] = base - 1.5F * unit(rng);
            r.optionMove[j] = 2;
        }
        r.skipPeak[j] = unit(rng) < 0.2F ? 1.0F : 0.1F + 0.9F * unit(rng);
    }
    for (size_t j = 1; j < n; ++j) {
        r.prefix[j] = r.prefix[j - 1] + (j <= count ? r.skipPeak[j - 1] : 0.0F);
    }
    return r;
}

TEST(LatticeAssignment, ClosedFormRowEqualsTheChain)
{
    std::mt19937 rng(5);
    int compared = 0;
    int leftOver = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        const size_t count = 1 + static_cast<size_t>(trial % 29);
        const RandomRow r = randomRow(rng, count);
        const size_t n = padded(count);
        std::vector<float> chainCell(n);
        std::vector<std::uint8_t> chainMove(n);
        std::vector<float> scanCell(n);
        std::vector<std::uint8_t> scanMove(n);
        leaveOverChain(r.option.data(), r.optionMove.data(), r.skipPeak.data(), count, chainCell.data(),
                       chainMove.data());
        leaveOverScan(r.option.data(), r.optionMove.data(), r.prefix.data(), count, scanCell.data(), scanMove.data());
        const float scale = *std::max_element(r.option.begin(), r.option.begin() + static_cast<long>(count)) +
                            r.prefix[count - 1];
        for (size_t j = 0; j < count; ++j) {
            ASSERT_NEAR(scanCell[j], chainCell[j], 1e-5F * scale) << "trial " << trial << " cell " << j;
            // Where the two options of the cell are apart by more than the
            // rounding, both forms take the same one.
            const float leave = j > 0 ? chainCell[j - 1] + r.skipPeak[j - 1] : INFINITY;
            if (std::abs(leave - r.option[j]) > 1e-4F * scale) {
                ASSERT_EQ(scanMove[j], chainMove[j]) << "trial " << trial << " cell " << j;
                ++compared;
                leftOver += chainMove[j] == 1 ? 1 : 0;
            }
        }
    }
    // Both options are taken often.
    EXPECT_GT(compared, 30000);
    EXPECT_GT(leftOver, compared / 5);
    EXPECT_LT(leftOver, compared * 4 / 5);
}

TEST(LatticeAssignment, ClosedFormRowLeavesOverOnlyWhenStrictlyCheaper)
{
    // Exact ties (small whole numbers, no rounding): the cell's own option wins.
    const std::vector<float> option = {1.0F, 2.0F, 4.0F, 3.0F, 9.0F, 0.0F, 0.0F, 0.0F};
    const std::vector<std::uint8_t> own = {0, 2, 0, 2, 0, 0, 0, 0};
    const std::vector<float> skipPeak = {1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 0.0F, 0.0F, 0.0F};
    const std::vector<float> prefix = {0.0F, 1.0F, 2.0F, 3.0F, 4.0F, 5.0F, 5.0F, 5.0F};
    std::vector<float> cell(8);
    std::vector<std::uint8_t> move(8);
    leaveOverScan(option.data(), own.data(), prefix.data(), 5, cell.data(), move.data());
    EXPECT_EQ(std::vector<float>(cell.begin(), cell.begin() + 5), (std::vector<float>{1.0F, 2.0F, 3.0F, 3.0F, 4.0F}));
    EXPECT_EQ(std::vector<std::uint8_t>(move.begin(), move.begin() + 5), (std::vector<std::uint8_t>{0, 2, 1, 2, 1}));
}

MatchParams defaults() { return MatchParams{}; }

struct Column {
    std::vector<float> rowT, rowGap, skipRow, noise3;
    std::vector<float> peakT, skipPeak;
};

Column evenRows(int rows, float gap)
{
    Column c;
    for (int i = 0; i < rows; ++i) {
        c.rowT.push_back(20.0F + gap * static_cast<float>(i));
        c.rowGap.push_back(gap);
        c.skipRow.push_back(1.0F);
        c.noise3.push_back(0.9F);
    }
    return c;
}

std::vector<int> assign(const Column& c, AssignRows how)
{
    std::vector<int> match;
    assignOrdered(c.rowT, c.rowGap, c.skipRow, c.noise3, c.peakT, c.skipPeak, defaults(), how, match);
    return match;
}

TEST(LatticeAssignment, HandMadeColumns)
{
    for (const AssignRows how : {AssignRows::kClosedForm, AssignRows::kChain}) {
        // A peak on every row but the third, and a stray between rows 4 and 5.
        Column c = evenRows(6, 10.0F);
        for (const float t : {20.2F, 29.7F, 50.3F, 60.0F, 65.1F, 70.4F}) {
            c.peakT.push_back(t);
            c.skipPeak.push_back(1.0F);
        }
        c.skipPeak[4] = 0.2F;  // the stray is faint
        EXPECT_EQ(assign(c, how), (std::vector<int>{0, 1, -1, 2, 3, 5}));
        // The whole column displaced by one and a half rows keeps its order.
        Column s = evenRows(5, 10.0F);
        for (int i = 0; i < 5; ++i) {
            s.peakT.push_back(s.rowT[static_cast<size_t>(i)] + 15.0F);
            s.skipPeak.push_back(1.0F);
        }
        EXPECT_EQ(assign(s, how), (std::vector<int>{0, 1, 2, 3, 4}));
        // Peaks beyond every row's reach are left over.
        Column far = evenRows(3, 10.0F);
        for (const float t : {-100.0F, 20.0F, 400.0F}) {
            far.peakT.push_back(t);
            far.skipPeak.push_back(1.0F);
        }
        EXPECT_EQ(assign(far, how), (std::vector<int>{1, -1, -1}));
        // No peaks: every row skipped.
        Column none = evenRows(4, 10.0F);
        EXPECT_EQ(assign(none, how), (std::vector<int>{-1, -1, -1, -1}));
    }
}

// Columns as the matcher sees them: packed far rows whose spots merge,
// missing dots, stray peaks, runs displaced by several pixels, a coarse
// motion off by up to a row and a half.
Column randomColumn(std::mt19937& rng)
{
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    const int rows = 4 + static_cast<int>(unit(rng) * 17.0F);
    Column c;
    float t = 10.0F;
    for (int i = 0; i < rows; ++i) {
        const float gap = 2.5F + 0.6F * static_cast<float>(i) + unit(rng);
        t += gap;
        c.rowT.push_back(t);
        c.rowGap.push_back(gap);
        c.skipRow.push_back(std::max(0.2F, 0.5F + 0.5F * unit(rng)));
        c.noise3.push_back(0.3F + 1.2F * unit(rng));
    }
    const float motion = (unit(rng) - 0.5F) * 3.0F * c.rowGap[static_cast<size_t>(rows / 2)];
    const int runFrom = static_cast<int>(unit(rng) * static_cast<float>(rows));
    const float runShift = unit(rng) < 0.3F ? 2.0F + 6.0F * unit(rng) : 0.0F;
    for (int i = 0; i < rows; ++i) {
        if (unit(rng) < 0.15F) {
            continue;  // missing
        }
        const auto u = static_cast<size_t>(i);
        float at = c.rowT[u] + motion + (i >= runFrom ? runShift : 0.0F) + (unit(rng) - 0.5F) * c.noise3[u];
        c.peakT.push_back(at);
        c.skipPeak.push_back(std::min(1.0F, 0.3F + unit(rng)));
        if (unit(rng) < 0.15F) {
            at += c.rowGap[u] * (0.3F + 0.5F * unit(rng));
            c.peakT.push_back(at);  // a stray
            c.skipPeak.push_back(0.2F * unit(rng) + 0.05F);
        }
    }
    std::sort(c.peakT.begin(), c.peakT.end());
    return c;
}

TEST(LatticeAssignment, ClosedFormTakesTheChainsAssignment)
{
    std::mt19937 rng(11);
    int matched = 0;
    int skipped = 0;
    int strays = 0;
    for (int trial = 0; trial < 4000; ++trial) {
        const Column c = randomColumn(rng);
        const std::vector<int> chain = assign(c, AssignRows::kChain);
        const std::vector<int> closed = assign(c, AssignRows::kClosedForm);
        ASSERT_EQ(closed, chain) << "trial " << trial;
        const int taken = static_cast<int>(std::count_if(chain.begin(), chain.end(), [](int p) { return p >= 0; }));
        matched += taken;
        skipped += static_cast<int>(chain.size()) - taken;
        strays += static_cast<int>(c.peakT.size()) - taken;
    }
    // Every kind of move occurs often.
    EXPECT_GT(matched, 20000);
    EXPECT_GT(skipped, 5000);
    EXPECT_GT(strays, 3000);
}

}  // namespace
}  // namespace activelight::vision
