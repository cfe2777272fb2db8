// Rig calibration file I/O and projection.
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/persistence.hpp>

#include <cmath>
#include <exception>

namespace activelight::vision {

bool projectToImage(const RigCalibration& rig, const cv::Vec3d& roverPoint, cv::Point2d& pixel)
{
    const cv::Vec3d camera = rig.roverFromCamera.t() * (roverPoint - rig.cameraPosition);
    if (camera[2] <= 1e-9) {
        return false;
    }
    const double xn = camera[0] / camera[2];
    const double yn = camera[1] / camera[2];
    const double r2 = xn * xn + yn * yn;
    const double radial = 1.0 + rig.k1 * r2 + rig.k2 * r2 * r2;
    pixel.x = rig.fx * xn * radial + rig.cx;
    pixel.y = rig.fy * yn * radial + rig.cy;
    return true;
}

Status saveRigCalibration(const RigCalibration& rig, const std::string& path)
{
    try {
        cv::FileStorage fs(path, cv::FileStorage::WRITE);
        if (!fs.isOpened()) {
            return Status::error(path + ": cannot open for writing");
        }
        fs << "format" << "activelight-rig-calibration" << "version" << 1;
        fs << "width" << rig.width << "height" << rig.height;
        fs << "fx" << rig.fx << "fy" << rig.fy << "cx" << rig.cx << "cy" << rig.cy;
        fs << "k1" << rig.k1 << "k2" << rig.k2;
        fs << "rover_from_camera" << cv::Mat(rig.roverFromCamera);
        fs << "camera_position" << cv::Mat(rig.cameraPosition);
        fs << "laser_origin" << cv::Mat(rig.laserOrigin);
        fs << "rows" << rig.rows << "cols" << rig.cols;
        cv::Mat beams(static_cast<int>(rig.beamDirections.size()), 3, CV_64F);
        for (int i = 0; i < beams.rows; ++i) {
            for (int k = 0; k < 3; ++k) {
                beams.at<double>(i, k) = rig.beamDirections[static_cast<size_t>(i)][k];
            }
        }
        fs << "beam_directions" << beams;
        return Status::ok();
    } catch (const std::exception& e) {
        return Status::error(path + ": " + e.what());
    }
}

namespace {

Status readMatx(const cv::FileStorage& fs, const char* key, int rows, int cols, cv::Mat& out,
                const std::string& path)
{
    fs[key] >> out;
    if (out.empty() || out.rows != rows || out.cols != cols) {
        return Status::error(path + ": key '" + key + "' must be a " + std::to_string(rows) + "x" +
                             std::to_string(cols) + " matrix");
    }
    out.convertTo(out, CV_64F);
    return Status::ok();
}

}  // namespace

Expected<RigCalibration> loadRigCalibration(const std::string& path)
{
    try {
        cv::FileStorage fs(path, cv::FileStorage::READ);
        if (!fs.isOpened()) {
            return Status::error(path + ": cannot open or parse rig calibration");
        }
        if (static_cast<std::string>(fs["format"]) != "activelight-rig-calibration") {
            return Status::error(path + ": key 'format' must be \"activelight-rig-calibration\"");
        }
        RigCalibration rig;
        rig.width = static_cast<int>(fs["width"]);
        rig.height = static_cast<int>(fs["height"]);
        if (rig.width <= 0 || rig.height <= 0 || rig.width > 8192 || rig.height > 8192) {
            return Status::error(path + ": keys 'width'/'height' must be in [1, 8192]");
        }
        rig.fx = static_cast<double>(fs["fx"]);
        rig.fy = static_cast<double>(fs["fy"]);
        rig.cx = static_cast<double>(fs["cx"]);
        rig.cy = static_cast<double>(fs["cy"]);
        rig.k1 = static_cast<double>(fs["k1"]);
        rig.k2 = static_cast<double>(fs["k2"]);
        if (!(rig.fx > 0.0) || !(rig.fy > 0.0)) {
            return Status::error(path + ": keys 'fx'/'fy' must be positive focal lengths in pixels");
        }
        cv::Mat m;
        if (auto s = readMatx(fs, "rover_from_camera", 3, 3, m, path); !s) {
            return s;
        }
        rig.roverFromCamera = cv::Matx33d(m.ptr<double>());
        if (auto s = readMatx(fs, "camera_position", 3, 1, m, path); !s) {
            return s;
        }
        rig.cameraPosition = cv::Vec3d(m.ptr<double>());
        if (auto s = readMatx(fs, "laser_origin", 3, 1, m, path); !s) {
            return s;
        }
        rig.laserOrigin = cv::Vec3d(m.ptr<double>());
        rig.rows = static_cast<int>(fs["rows"]);
        rig.cols = static_cast<int>(fs["cols"]);
        if (rig.rows < 2 || rig.cols < 2 || rig.rows > 64 || rig.cols > 64) {
            return Status::error(path + ": keys 'rows'/'cols' must be in [2, 64]");
        }
        if (auto s = readMatx(fs, "beam_directions", rig.rows * rig.cols, 3, m, path); !s) {
            return s;
        }
        rig.beamDirections.resize(static_cast<size_t>(rig.rows * rig.cols));
        for (int i = 0; i < m.rows; ++i) {
            cv::Vec3d d(m.ptr<double>(i));
            const double n = cv::norm(d);
            if (!(n > 1e-9) || !std::isfinite(n)) {
                return Status::error(path + ": key 'beam_directions' row " + std::to_string(i) +
                                     " is not a direction");
            }
            rig.beamDirections[static_cast<size_t>(i)] = d / n;
        }
        return rig;
    } catch (const std::exception& e) {
        return Status::error(path + ": " + e.what());
    }
}

}  // namespace activelight::vision
