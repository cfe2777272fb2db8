// Internal: OpenCV's 8-bit BGR -> HSV conversion (hue 0..179) for single
// pixels, with the same integer tables and rounding as cv::cvtColor, so code
// that only needs the hue or saturation of some pixels need not convert the
// whole image.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace activelight::vision::detail {

class HsvPixel {
public:
    static const HsvPixel& instance()
    {
        static const HsvPixel tables;
        return tables;
    }

    // Saturation 0..255 of a pixel whose brightest channel is v and whose
    // brightest minus darkest channel is diff.
    int saturation(int v, int diff) const { return (diff * sdiv_[v] + kHalf) >> kShift; }

    // Hue 0..179 of the BGR pixel (b, g, r) with brightest channel v.
    int hue(int b, int g, int r, int v, int diff) const
    {
        // Selected with masks, not branches, as OpenCV does.
        const int vr = v == r ? -1 : 0;
        const int vg = v == g ? -1 : 0;
        int h = (vr & (g - b)) + (~vr & ((vg & (b - r + 2 * diff)) + (~vg & (r - g + 4 * diff))));
        h = (h * hdiv_[diff] + kHalf) >> kShift;
        return h + (h < 0 ? 180 : 0);
    }

    // Hue of a BGR pixel given by pointer.
    int hueOf(const std::uint8_t* bgr) const
    {
        const int b = bgr[0];
        const int g = bgr[1];
        const int r = bgr[2];
        const int v = std::max({b, g, r});
        return hue(b, g, r, v, v - std::min({b, g, r}));
    }

private:
    static constexpr int kShift = 12;
    static constexpr int kHalf = 1 << (kShift - 1);

    HsvPixel()
    {
        sdiv_[0] = 0;
        hdiv_[0] = 0;
        for (int i = 1; i < 256; ++i) {
            sdiv_[static_cast<size_t>(i)] =
                static_cast<int>(std::lround((255 << kShift) / static_cast<double>(i)));
            hdiv_[static_cast<size_t>(i)] =
                static_cast<int>(std::lround((180 << kShift) / (6.0 * i)));
        }
    }

    std::array<int, 256> sdiv_{};
    std::array<int, 256> hdiv_{};
};

}  // namespace activelight::vision::detail
