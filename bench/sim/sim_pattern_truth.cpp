// Per-frame ground truth of where the simulator put the dot pattern in the
// image: for a clip's scenario, the mean image row of the nearest and the
// farthest row of dots, how many of their beams are visible, the frame-to-frame
// jump of the nearest row and the camera's auto-gain. Compared with a
// detector's vibration estimate (lattice_probe's shift) it tells a tracking
// error from dots that really went dark. With a frame number (or `all`), every
// beam of that frame (of every frame) instead: frame, row, column, returned,
// visible, image position, height of the struck point and whether it counts
// as an obstacle.
//
//   activelight_sim_pattern_truth CLIP_DIR/scenario.yaml [FRAME|all]
#include "activelight/sim/renderer.h"
#include "activelight/sim/scenario.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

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
    if (argc != 2 && argc != 3) {
        std::cerr << "usage: activelight_sim_pattern_truth SCENARIO.yaml [FRAME|all]\n";
        return 2;
    }
    int beamFrame = -1;
    bool allBeams = false;
    if (argc == 3 && std::string(argv[2]) == "all") {
        allBeams = true;
    } else if (argc == 3) {
        char* end = nullptr;
        const long value = std::strtol(argv[2], &end, 10);
        if (end == argv[2] || *end != '\0' || value < 0) {
            std::cerr << "activelight_sim_pattern_truth: FRAME must be a frame number, got '" << argv[2] << "'\n";
            return 2;
        }
        beamFrame = static_cast<int>(value);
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
    if (beamFrame < 0 && !allBeams) {
        std::printf("frame,t_s,gain,near_visible,near_y,far_visible,far_y,near_jump\n");
    } else {
        std::printf("frame,row,col,returned,visible,x,y,height_m,obstacle\n");
    }
    while (sequence.next(frame)) {
        if (frame.beams.size() != static_cast<size_t>(rows * cols)) {
            std::cerr << "activelight_sim_pattern_truth: " << frame.beams.size() << " beams, expected " << rows * cols
                      << "\n";
            return 1;
        }
        if (beamFrame >= 0 || allBeams) {
            const int index = sequence.index() - 1;
            if (!allBeams && index != beamFrame) {
                continue;
            }
            for (int i = 0; i < rows * cols; ++i) {
                const BeamSample& b = frame.beams[static_cast<size_t>(i)];
                std::printf("%d,%d,%d,%d,%d,%.2f,%.2f,%.4f,%d\n", index, i / cols, i % cols, b.returned ? 1 : 0,
                            b.visible ? 1 : 0, b.pixel.x, b.pixel.y, b.heightM, b.obstacle ? 1 : 0);
            }
            if (!allBeams) {
                return 0;
            }
            continue;
        }
        const RowTruth nearRow = rowTruth(frame, 0, cols), farRow = rowTruth(frame, rows - 1, cols);
        const double jump = previousNear >= 0.0 && nearRow.visible > 0 ? nearRow.meanY - previousNear : 0.0;
        std::printf("%d,%.3f,%.3f,%d,%.2f,%d,%.2f,%+.2f\n", sequence.index() - 1, frame.timeS, frame.gain,
                    nearRow.visible, nearRow.meanY, farRow.visible, farRow.meanY, jump);
        previousNear = nearRow.visible > 0 ? nearRow.meanY : -1.0;
    }
    if (beamFrame >= 0) {
        std::cerr << "activelight_sim_pattern_truth: the clip has no frame " << beamFrame << "\n";
        return 1;
    }
    return 0;
}
