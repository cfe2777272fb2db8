// Rig construction: grating beam directions and camera model.
#include "activelight/sim/rig.h"

#include <algorithm>
#include <cmath>

namespace activelight::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

cv::Matx33d rotationY(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d rotationZ(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    return {c, -s, 0, s, c, 0, 0, 0, 1};
}

void buildBeams(const RigParams& p, vision::RigCalibration& rig)
{
    const double centre = 0.5 * (p.patternNear + p.patternFar);
    const double delta = std::atan2(p.laserHeight, centre - p.laserX);  // depression of the central beam
    const cv::Vec3d fwd(std::cos(delta), 0.0, -std::sin(delta));
    const cv::Vec3d left(0.0, 1.0, 0.0);
    const cv::Vec3d up(std::sin(delta), 0.0, std::cos(delta));
    const double thetaNear = std::atan2(p.laserHeight, p.patternNear - p.laserX);
    const double thetaFar = std::atan2(p.laserHeight, p.patternFar - p.laserX);
    const double bNear = std::sin(delta - thetaNear);
    const double bFar = std::sin(delta - thetaFar);
    const double k = p.patternWidth * std::sin(delta) / (2.0 * p.laserHeight);
    const double aMax = k / std::sqrt(1.0 + k * k);
    rig.rows = p.rows;
    rig.cols = p.cols;
    rig.laserOrigin = cv::Vec3d(p.laserX, 0.0, p.laserHeight);
    rig.beamDirections.clear();
    for (int r = 0; r < p.rows; ++r) {
        const double b = bNear + (bFar - bNear) * r / (p.rows - 1);
        for (int c = 0; c < p.cols; ++c) {
            const double a = aMax * (1.0 - 2.0 * c / (p.cols - 1));
            const double f = std::sqrt(std::max(0.0, 1.0 - a * a - b * b));
            cv::Vec3d d = f * fwd + a * left + b * up;
            rig.beamDirections.push_back(d / cv::norm(d));
        }
    }
}

}  // namespace

bool flatGroundHit(const vision::RigCalibration& rig, int beam, cv::Vec3d& point)
{
    const cv::Vec3d& d = rig.beamDirections.at(static_cast<size_t>(beam));
    if (d[2] >= -1e-9) {
        return false;
    }
    const double t = -rig.laserOrigin[2] / d[2];
    point = rig.laserOrigin + t * d;
    return true;
}

vision::RigCalibration buildRig(const RigParams& p, int width, int height)
{
    vision::RigCalibration rig;
    rig.width = width;
    rig.height = height;
    buildBeams(p, rig);
    rig.cameraPosition = cv::Vec3d(p.cameraX, p.cameraY, p.cameraHeight);
    const double centre = 0.5 * (p.patternNear + p.patternFar);
    const double pitch = p.cameraPitchDeg ? *p.cameraPitchDeg * kDeg
                                          : std::atan2(p.cameraHeight, centre - p.cameraX);
    // Camera axes (x right, y down, z forward) in the rover frame for a level camera.
    const cv::Matx33d base(0, 0, 1, -1, 0, 0, 0, -1, 0);
    rig.roverFromCamera = rotationZ(p.cameraYawDeg * kDeg) * rotationY(pitch) * base *
                          rotationZ(p.cameraRollDeg * kDeg);
    rig.cx = 0.5 * width;
    rig.cy = 0.5 * height;
    rig.k1 = p.k1;
    rig.k2 = p.k2;
    if (p.hfovDeg) {
        rig.fx = 0.5 * width / std::tan(0.5 * *p.hfovDeg * kDeg);
    } else {
        // Largest normalised extent of the flat-ground pattern, then fit it.
        double maxX = 1e-6, maxY = 1e-6;
        for (int i = 0; i < rig.rows * rig.cols; ++i) {
            cv::Vec3d g;
            if (!flatGroundHit(rig, i, g)) {
                continue;
            }
            const cv::Vec3d c = rig.roverFromCamera.t() * (g - rig.cameraPosition);
            if (c[2] > 1e-6) {
                maxX = std::max(maxX, std::abs(c[0] / c[2]));
                maxY = std::max(maxY, std::abs(c[1] / c[2]));
            }
        }
        rig.fx = std::min(0.85 * 0.5 * width / maxX, 0.80 * 0.5 * height / maxY);
    }
    rig.fy = rig.fx;
    return rig;
}

}  // namespace activelight::sim
