// Per-frame ground truth of where the simulator put the dot pattern in the
// image: for a clip's scenario, the mean image row of the nearest and the
// farthest row of dots, how many of their beams are visible, the frame-to-frame
// jump of the nearest row and the camera's auto-gain. Compared with a
// detector's vibration estimate (lattice_probe's shift) it tells a tracking
// error from dots that really went dark.
//
//   activelight_sim_pattern_truth CLIP_DIR/scenario.yaml
#include "activelight/sim/renderer.h"
#include "activelight/sim/scenario.h"

#include <cstdio>
#include <iostream>

namespace {

using namespace activelight::sim;

struct RowTruth {
    double meanY = 0.0;
    int visible = 0;
};

RowTruth rowTruth(const RenderedFrame& frame, int row, int cols)
{
    RowTruth t;
    double sum = 0.0;
    for (int c = 0; c < cols; ++c) {
        const BeamSample& b = frame.beams[static_cast<size_t>(row * cols + c)];
        if (b.visible) {
            sum += b.pixel.y;
            ++t.visible;
        }
    }
    t.meanY = t.visible > 0 ? sum / t.visible : -1.0;
    return t;
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::cerr << "usage: activelight_sim_pattern_truth SCENARIO.yaml\n";
        return 2;
    }
    auto scenario = loadScenario(argv[1]);
    if (!scenario) {
        std::cerr << "activelight_sim_pattern_truth: " << scenario.error() << "\n";
        return 1;
    }
    const int rows = scenario->rig.rows, cols = scenario->rig.cols;
    FrameSequence sequence(*scenario);
    RenderedFrame frame;
    double previousNear = -1.0;
    std::printf("frame,t_s,gain,near_visible,near_y,far_visible,far_y,near_jump\n");
    while (sequence.next(frame)) {
        if (frame.beams.size() != static_cast<size_t>(rows * cols)) {
            std::cerr << "activelight_sim_pattern_truth: " << frame.beams.size() << " beams, expected " << rows * cols
                      << "\n";
            return 1;
        }
        const RowTruth nearRow = rowTruth(frame, 0, cols), farRow = rowTruth(frame, rows - 1, cols);
        const double jump = previousNear >= 0.0 && nearRow.visible > 0 ? nearRow.meanY - previousNear : 0.0;
        std::printf("%d,%.3f,%.3f,%d,%.2f,%d,%.2f,%+.2f\n", sequence.index() - 1, frame.timeS, frame.gain,
                    nearRow.visible, nearRow.meanY, farRow.visible, farRow.meanY, jump);
        previousNear = nearRow.visible > 0 ? nearRow.meanY : -1.0;
    }
    return 0;
}
