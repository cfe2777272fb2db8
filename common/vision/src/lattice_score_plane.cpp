// The per-frame score plane shared by the lattice detector's stages.
#include "lattice_model.h"

#include <algorithm>

namespace activelight::vision {

void ScorePlane::reset(const cv::Mat& frameBgr, const SpotScorer& scorer)
{
    CV_Assert(frameBgr.type() == CV_8UC3);
    frame_ = frameBgr;
    scorer_ = scorer;
    scores_.create(frameBgr.size(), CV_32F);
    const auto rows = static_cast<size_t>(frameBgr.rows);
    lo_.assign(rows, 0);
    hi_.assign(rows, 0);
    scored_ = 0;
}

void ScorePlane::cover(cv::Rect box)
{
    box &= cv::Rect(0, 0, frame_.cols, frame_.rows);
    for (int y = box.y; y < box.y + box.height; ++y) {
        row(y, box.x, box.x + box.width);
    }
}

void ScorePlane::extend(int y, int x0, int x1)
{
    x0 = std::max(x0, 0);
    x1 = std::min(x1, frame_.cols);
    if (x0 >= x1) {
        return;
    }
    const auto uy = static_cast<size_t>(y);
    int& lo = lo_[uy];
    int& hi = hi_[uy];
    const std::uint8_t* pixels = frame_.ptr<std::uint8_t>(y);
    float* out = scores_.ptr<float>(y);
    auto score = [&](int a, int b) {
        scoreRow(scorer_, pixels + 3 * a, b - a, out + a);
        scored_ += b - a;
    };
    if (lo >= hi) {
        score(x0, x1);
        lo = x0;
        hi = x1;
        return;
    }
    // One interval per row: a request beside it also scores the gap.
    if (x0 < lo) {
        score(x0, lo);
        lo = x0;
    }
    if (x1 > hi) {
        score(hi, x1);
        hi = x1;
    }
}

}  // namespace activelight::vision
