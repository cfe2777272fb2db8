// Contact sheet rendering.
#include "activelight/sim/contact_sheet.h"

#include "activelight/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>

namespace activelight::sim {

Expected<cv::Mat> renderContactSheet(const Scenario& scenario, int cols, int rows)
{
    if (cols < 1 || rows < 1 || cols * rows > 64) {
        return Status::error("contact sheet: 1-64 tiles");
    }
    Renderer renderer(scenario);
    const int frames = renderer.layout().frames;
    const int tiles = std::min(cols * rows, frames);
    const int w = scenario.camera.width, h = scenario.camera.height;
    cv::Mat sheet(rows * (h + 4) + 4, cols * (w + 4) + 4, CV_8UC3, cv::Scalar(40, 40, 40));
    const double dt = 1.0 / scenario.camera.fps;
    int next = 0;
    for (int f = 0; f < frames && next < tiles; ++f) {
        if (f > 0) {
            renderer.advance(dt);
        }
        const int wanted = tiles == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(next) * (frames - 1) / (tiles - 1)));
        if (f != wanted) {
            (void)renderer.render();  // keep the auto-gain history as in the clip
            continue;
        }
        RenderedFrame rf = renderer.render();
        char text[96];
        if (rf.truth.obstacle) {
            std::snprintf(text, sizeof text, "#%d %.1fs %s %.2fm", f, rf.timeS, rf.truth.kind.c_str(),
                          rf.truth.distanceM.value_or(0.0));
        } else {
            std::snprintf(text, sizeof text, "#%d %.1fs clear", f, rf.timeS);
        }
        const double fontScale = 0.4 * w / 320.0;
        cv::putText(rf.bgr, text, {4, static_cast<int>(14 * w / 320.0)}, cv::FONT_HERSHEY_SIMPLEX, fontScale,
                    rf.truth.obstacle ? cv::Scalar(60, 220, 255) : cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
        const int r = next / cols, c = next % cols;
        rf.bgr.copyTo(sheet(cv::Rect(4 + c * (w + 4), 4 + r * (h + 4), w, h)));
        ++next;
    }
    return sheet;
}

}  // namespace activelight::sim
