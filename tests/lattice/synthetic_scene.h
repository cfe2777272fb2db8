// Test helper: renders laser dot-matrix scenes from first principles (a rig,
// a height field, Gaussian spots on a textured ground) so lattice tests know
// the exact truth: where every beam lands and how high.
#pragma once

#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/mat.hpp>

#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace activelight::vision::test {

// Surface height (m) at rover-frame (x, y); nullopt = no surface (precipice).
using HeightField = std::function<std::optional<double>(double x, double y)>;

HeightField flatGround();
HeightField withBox(HeightField base, double x0, double x1, double y0, double y1, double height);
HeightField withTrench(HeightField base, double x0, double x1, double depth);
HeightField withPrecipice(HeightField base, double edgeX);
HeightField withSlope(HeightField base, double gradientX, double gradientY);
// Smooth random bumps of about `amplitude` metres (rough clear terrain).
HeightField withRoughness(HeightField base, double amplitude, unsigned seed);

struct RenderOptions {
    cv::Point2f shift{0.0F, 0.0F};  // camera shake, pixels
    double spotSigmaPx = 1.0;       // at 320 px width; scaled with the width
    double spotGain = 1.0;          // brightness of the spots
    int jpegQuality = 0;            // 0 = no JPEG round trip
    int colourLevel = 100;          // 0 = grey, 100 = full colour
    double noiseSigma = 2.0;        // sensor noise, grey levels
    unsigned seed = 1;              // noise and texture
    int dimFromRow = -1;            // beams of this row and farther: spotGain x dimGain (-1 = none)
    double dimGain = 1.0;
    std::vector<int> hiddenBeams{};  // beams (row-major) whose spot is not drawn
    // Spots of the laser's colour that are no beam's (glints of the ground),
    // image position before `shift` and gain.
    std::vector<std::pair<cv::Point2f, double>> strays{};
};

// A rig like the thesis' rover: camera 1.3 m high looking 2.5 m ahead,
// laser 0.9 m high, 20x20 beams landing on [2, 3] m x [-0.5, 0.5] m.
RigCalibration makeRig(int width, int height);

// The rig rigidly rotated about the rover frame's origin (on the ground below
// the front edge): `pitchRad` about the y axis (positive: nose down), then
// `rollRad` about the x axis, and lifted by `bounceM` - the shaking of a rover
// on rough ground, which moves camera and laser together.
RigCalibration shakeRig(const RigCalibration& rig, double pitchRad, double rollRad, double bounceM);

// Renders the scene; `truthHeight` (if given) receives each beam's hit height
// (NaN where the beam has no visible return), row-major.
cv::Mat renderScene(const RigCalibration& rig, const HeightField& field, const RenderOptions& options,
                    std::vector<double>* truthHeight = nullptr);

}  // namespace activelight::vision::test
