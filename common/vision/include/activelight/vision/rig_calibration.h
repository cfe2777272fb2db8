// Geometry of the laser/camera rig, written by activelight-sim (or a real rig
// calibration) and read by the lattice detector for metric heights.
//
// Rover frame: origin on the ground plane directly below the centre of the
// rover's front edge; x forward, y left, z up; metres. "Distance from the
// rover front" is the x coordinate of a point in this frame.
// Camera frame: OpenCV convention (x right, y down, z along the optical axis).
#pragma once

#include "activelight/base/status.h"

#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>

#include <string>
#include <vector>

namespace activelight::vision {

struct RigCalibration {
    // Camera intrinsics for the image size below (pixels).
    int width = 320;
    int height = 240;
    double fx = 0.0;
    double fy = 0.0;
    double cx = 0.0;
    double cy = 0.0;
    double k1 = 0.0;  // radial distortion, normalised coordinates
    double k2 = 0.0;

    // Camera pose: rotation taking camera-frame vectors to the rover frame,
    // and the camera centre in the rover frame (metres).
    cv::Matx33d roverFromCamera = cv::Matx33d::eye();
    cv::Vec3d cameraPosition{0.0, 0.0, 1.4};

    // Laser: origin in the rover frame (metres) and unit beam directions in
    // the rover frame, row-major rows x cols (row 0 = nearest the rover,
    // column 0 = leftmost as seen by the camera).
    cv::Vec3d laserOrigin{0.0, 0.0, 1.0};
    int rows = 20;
    int cols = 20;
    std::vector<cv::Vec3d> beamDirections;
};

// Projects a rover-frame point into the image (with distortion). Returns
// false when the point is behind the camera.
bool projectToImage(const RigCalibration& rig, const cv::Vec3d& roverPoint, cv::Point2d& pixel);

// JSON or YAML (by extension), via cv::FileStorage. Errors name the file and key.
Status saveRigCalibration(const RigCalibration& rig, const std::string& path);
Expected<RigCalibration> loadRigCalibration(const std::string& path);

}  // namespace activelight::vision
