// Contact sheet rendering.
#include "activelight/sim/contact_sheet.h"

#include "activelight/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace activelight::sim {

Expected<cv::Mat> renderContactSheet(const Scenario& scenario, int cols, int rows)
{
    if (cols < 1 || rows < 1 || cols * rows > 64) {
        return Status::error("contact sheet: 1-64 tiles");
    }
    FrameSequence seq(scenario);
    std::vector<RenderedFrame> frames;
    RenderedFrame rf;
    while (seq.next(rf)) {
        frames.push_back(std::move(rf));
    }
    const int n = static_cast<int>(frames.size());
    const int tiles = std::min(cols * rows, n);
    const int w = scenario.camera.width, h = scenario.camera.height;
    cv::Mat sheet(rows * (h + 4) + 4, cols * (w + 4) + 4, CV_8UC3, cv::Scalar(40, 40, 40));
    for (int k = 0; k < tiles; ++k) {
        const int f = tiles == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(k) * (n - 1) / (tiles - 1)));
        RenderedFrame& fr = frames[static_cast<size_t>(f)];
        char text[96];
        if (fr.truth.obstacle) {
            std::snprintf(text, sizeof text, "#%d %.1fs %s %.2fm", f, fr.timeS, fr.truth.kind.c_str(),
                          fr.truth.distanceM.value_or(0.0));
        } else {
            std::snprintf(text, sizeof text, "#%d %.1fs clear", f, fr.timeS);
        }
        const double fontScale = 0.4 * w / 320.0;
        cv::putText(fr.bgr, text, {4, static_cast<int>(14 * w / 320.0)}, cv::FONT_HERSHEY_SIMPLEX, fontScale,
                    fr.truth.obstacle ? cv::Scalar(60, 220, 255) : cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
        fr.bgr.copyTo(sheet(cv::Rect(4 + (k % cols) * (w + 4), 4 + (k / cols) * (h + 4), w, h)));
    }
    return sheet;
}

}  // namespace activelight::sim
