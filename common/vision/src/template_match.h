// Internal: the template detector's correlation over a small search window.
//
// The detector matches the whole reference pattern but moves it by a few
// pixels only, so cv::matchTemplate's DFT of the pattern costs far more than
// the few offsets it is needed at. DirectTemplateMatcher computes the same
// normalised measures (TM_SQDIFF_NORMED, TM_CCORR_NORMED, TM_CCOEFF_NORMED)
// of an 8-bit template over an 8-bit image directly at every offset: the
// cross-correlation as exact integer sums (16 pixels per SIMD step), the
// window sums and sums of squares from integral images, and the result with
// cv::matchTemplate's normalisation and its rules for degenerate windows
// (OpenCV 4); the tests check both agree within float rounding.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace activelight::vision::detail {

class DirectTemplateMatcher {
public:
    // The template (8-bit, one channel, not empty); keeps a zero-padded copy
    // and its sums.
    void setTemplate(const cv::Mat& templ8);
    // cv::matchTemplate(image8, template, result, method) for one of the
    // three normalised methods; image8 (8-bit, one channel) at least as large
    // as the template. result: CV_32F, (W - w + 1) x (H - h + 1).
    void match(const cv::Mat& image8, int method, cv::Mat& result);

    // Whether the direct computation costs fewer instructions than
    // cv::matchTemplate's DFT for an image of this size: it does when the
    // result has few positions (the cost of both grows with the pattern's
    // area, the direct one also with the number of positions).
    static bool cheaperThanDft(cv::Size image, cv::Size templ);

private:
    // The template, columns padded with zeros to a multiple of 16: 16-bit,
    // even then odd pixels of each 16 (SIMD), or 8-bit as it is.
    cv::Mat templ_;
    cv::Mat image_;      // the image, padded on the right by 16 zero columns
    cv::Mat sum_;        // integral image of the image (CV_32S)
    cv::Mat sqsum_;      // integral of squares (CV_64F)
    std::vector<std::uint64_t> cross_;
    cv::Size size_;      // template size without padding
    std::int64_t sumT_ = 0;
    std::int64_t sumT2_ = 0;
};

}  // namespace activelight::vision::detail
