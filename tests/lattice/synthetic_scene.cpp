// Test helper: ray-cast laser dot scenes with known truth (see synthetic_scene.h).
#include "synthetic_scene.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace activelight::vision::test {

HeightField flatGround()
{
    return [](double, double) { return std::optional<double>(0.0); };
}

HeightField withBox(HeightField base, double x0, double x1, double y0, double y1, double height)
{
    return [=](double x, double y) -> std::optional<double> {
        if (x >= x0 && x <= x1 && y >= y0 && y <= y1) {
            return height;
        }
        return base(x, y);
    };
}

HeightField withTrench(HeightField base, double x0, double x1, double depth)
{
    return [=](double x, double y) -> std::optional<double> {
        if (x >= x0 && x <= x1) {
            return -depth;
        }
        return base(x, y);
    };
}

HeightField withPrecipice(HeightField base, double edgeX)
{
    return [=](double x, double y) -> std::optional<double> {
        if (x >= edgeX) {
            return std::nullopt;
        }
        return base(x, y);
    };
}

HeightField withSlope(HeightField base, double gx, double gy)
{
    return [=](double x, double y) -> std::optional<double> {
        auto h = base(x, y);
        if (!h) {
            return h;
        }
        return *h + gx * (x - 2.5) + gy * y;
    };
}

HeightField withRoughness(HeightField base, double amplitude, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, 6.283);
    const double p1 = phase(rng);
    const double p2 = phase(rng);
    const double p3 = phase(rng);
    return [=](double x, double y) -> std::optional<double> {
        auto h = base(x, y);
        if (!h) {
            return h;
        }
        return *h + amplitude * (0.5 * std::sin(7.0 * x + p1) * std::cos(5.0 * y + p2) +
                                 0.5 * std::sin(13.0 * x + 11.0 * y + p3));
    };
}

RigCalibration makeRig(int width, int height)
{
    RigCalibration rig;
    rig.width = width;
    rig.height = height;
    rig.fx = 520.0 * width / 320.0;
    rig.fy = rig.fx;
    rig.cx = width / 2.0;
    rig.cy = height / 2.0;
    rig.cameraPosition = cv::Vec3d(-0.3, 0.0, 1.3);
    // Camera looks at (2.5, 0, 0): optical axis z, image x to the right (-y), image y down.
    const cv::Vec3d target(2.5, 0.0, 0.0);
    const cv::Vec3d z = cv::normalize(target - rig.cameraPosition);
    const cv::Vec3d x = cv::normalize(cv::Vec3d(0.0, -1.0, 0.0) - z * z.dot(cv::Vec3d(0.0, -1.0, 0.0)));
    const cv::Vec3d y = z.cross(x);
    for (int k = 0; k < 3; ++k) {
        rig.roverFromCamera(k, 0) = x[k];
        rig.roverFromCamera(k, 1) = y[k];
        rig.roverFromCamera(k, 2) = z[k];
    }
    rig.laserOrigin = cv::Vec3d(-0.1, 0.0, 0.9);
    rig.rows = 20;
    rig.cols = 20;
    for (int r = 0; r < rig.rows; ++r) {
        for (int c = 0; c < rig.cols; ++c) {
            const cv::Vec3d ground(2.0 + r / 19.0, 0.5 - c / 19.0, 0.0);
            rig.beamDirections.push_back(cv::normalize(ground - rig.laserOrigin));
        }
    }
    return rig;
}

RigCalibration shakeRig(const RigCalibration& rig, double pitchRad, double rollRad, double bounceM)
{
    const double cp = std::cos(pitchRad);
    const double sp = std::sin(pitchRad);
    const double cr = std::cos(rollRad);
    const double sr = std::sin(rollRad);
    // Nose down: a point ahead (+x) goes down (-z).
    const cv::Matx33d pitch(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    const cv::Matx33d roll(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    const cv::Matx33d rotation = roll * pitch;
    const cv::Vec3d lift(0.0, 0.0, bounceM);
    RigCalibration out = rig;
    out.roverFromCamera = rotation * rig.roverFromCamera;
    out.cameraPosition = rotation * rig.cameraPosition + lift;
    out.laserOrigin = rotation * rig.laserOrigin + lift;
    for (auto& d : out.beamDirections) {
        d = rotation * d;
    }
    return out;
}

namespace {

// First point along the beam that reaches the surface; nullopt when none within 6 m.
std::optional<cv::Vec3d> castBeam(const cv::Vec3d& origin, const cv::Vec3d& dir, const HeightField& field)
{
    for (double t = 0.0; t < 6.0; t += 0.002) {
        const cv::Vec3d p = origin + dir * t;
        const auto h = field(p[0], p[1]);
        if (h && p[2] <= *h) {
            return p;
        }
        if (p[2] < -2.0) {
            return std::nullopt;
        }
    }
    return std::nullopt;
}

bool visible(const cv::Vec3d& point, const cv::Vec3d& camera, const HeightField& field)
{
    const cv::Vec3d d = camera - point;
    const double len = cv::norm(d);
    for (double t = 0.01; t < len; t += 0.005) {
        const cv::Vec3d p = point + d * (t / len);
        const auto h = field(p[0], p[1]);
        if (h && p[2] < *h - 1e-3) {
            return false;
        }
    }
    return true;
}

cv::Mat texture(int width, int height, unsigned seed)
{
    cv::Mat noise(height, width, CV_32F);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::Mat coarse;
    cv::GaussianBlur(noise, coarse, cv::Size(0, 0), 3.0);
    cv::Mat img(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const float v = 55.0F + 60.0F * coarse.at<float>(y, x) + 8.0F * noise.at<float>(y, x);
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(0.7F * v), cv::saturate_cast<uchar>(0.85F * v),
                                                cv::saturate_cast<uchar>(v));
        }
    }
    return img;
}

}  // namespace

cv::Mat renderScene(const RigCalibration& rig, const HeightField& field, const RenderOptions& options,
                    std::vector<double>* truthHeight)
{
    cv::Mat base = texture(rig.width, rig.height, options.seed);
    cv::Mat laser(rig.height, rig.width, CV_32F, cv::Scalar(0));
    const double sigma = options.spotSigmaPx * rig.width / 320.0;
    const int reach = static_cast<int>(std::ceil(3.5 * sigma));
    if (truthHeight != nullptr) {
        truthHeight->assign(rig.beamDirections.size(), std::numeric_limits<double>::quiet_NaN());
    }
    const auto draw = [&](cv::Point2d px, double gain) {
        for (int y = static_cast<int>(px.y) - reach; y <= static_cast<int>(px.y) + reach; ++y) {
            for (int x = static_cast<int>(px.x) - reach; x <= static_cast<int>(px.x) + reach; ++x) {
                if (x >= 0 && y >= 0 && x < rig.width && y < rig.height) {
                    const double d2 = (x - px.x) * (x - px.x) + (y - px.y) * (y - px.y);
                    laser.at<float>(y, x) += static_cast<float>(gain * std::exp(-d2 / (2 * sigma * sigma)));
                }
            }
        }
    };
    for (const auto& [at, gain] : options.strays) {
        draw(cv::Point2d(at.x + options.shift.x, at.y + options.shift.y), gain);
    }
    for (size_t b = 0; b < rig.beamDirections.size(); ++b) {
        if (std::find(options.hiddenBeams.begin(), options.hiddenBeams.end(), static_cast<int>(b)) !=
            options.hiddenBeams.end()) {
            continue;
        }
        const auto hit = castBeam(rig.laserOrigin, rig.beamDirections[b], field);
        if (!hit || !visible(*hit, rig.cameraPosition, field)) {
            continue;
        }
        cv::Point2d px;
        if (!projectToImage(rig, *hit, px)) {
            continue;
        }
        px.x += options.shift.x;
        px.y += options.shift.y;
        if (truthHeight != nullptr) {
            (*truthHeight)[b] = (*hit)[2];
        }
        const bool dim = options.dimFromRow >= 0 && static_cast<int>(b) / rig.cols >= options.dimFromRow;
        draw(px, dim ? options.dimGain : 1.0);
    }
    cv::Mat out(rig.height, rig.width, CV_8UC3);
    cv::RNG rng(options.seed * 7919U + 1U);
    for (int y = 0; y < rig.height; ++y) {
        for (int x = 0; x < rig.width; ++x) {
            const float l = static_cast<float>(options.spotGain) * laser.at<float>(y, x);
            const cv::Vec3b t = base.at<cv::Vec3b>(y, x);
            // Red laser; strong spots saturate red and bleed into a white core.
            const float r = t[2] + 230.0F * l;
            const float g = t[1] + 60.0F * l + std::max(0.0F, 230.0F * l - 200.0F);
            const float bl = t[0] + 50.0F * l + std::max(0.0F, 230.0F * l - 200.0F);
            const auto n = static_cast<float>(rng.gaussian(options.noiseSigma));
            out.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(bl + n), cv::saturate_cast<uchar>(g + n),
                                                cv::saturate_cast<uchar>(r + n));
        }
    }
    if (options.colourLevel < 100) {
        cv::Mat grey;
        cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
        cv::cvtColor(grey, grey, cv::COLOR_GRAY2BGR);
        const double a = options.colourLevel / 100.0;
        cv::addWeighted(out, a, grey, 1.0 - a, 0.0, out);
    }
    if (options.jpegQuality > 0) {
        std::vector<uchar> buffer;
        cv::imencode(".jpg", out, buffer, {cv::IMWRITE_JPEG_QUALITY, options.jpegQuality});
        out = cv::imdecode(buffer, cv::IMREAD_COLOR);
    }
    return out;
}

}  // namespace activelight::vision::test
