// The whole-factor area reduction of the segmented view.
#include "activelight/vision/detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace activelight::vision {

int reductionFactor(int width, int maxWidth)
{
    if (maxWidth <= 0 || width <= maxWidth) {
        return 1;
    }
    return (width + maxWidth - 1) / maxWidth;
}

cv::Mat reduceToWidth(const cv::Mat& image, int maxWidth, cv::Mat& buffer)
{
    const int factor = reductionFactor(image.cols, maxWidth);
    if (factor == 1) {
        return image;
    }
    const cv::Size size(std::max(1, image.cols / factor), std::max(1, image.rows / factor));
    // Whole blocks only, so every reduced pixel is the plain mean of f x f.
    const cv::Rect blocks(0, 0, size.width * factor, std::min(image.rows, size.height * factor));
    cv::resize(image(blocks), buffer, size, 0.0, 0.0, cv::INTER_AREA);
    return buffer;
}

}  // namespace activelight::vision
