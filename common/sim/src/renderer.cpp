// Frame rendering: rig pose, beam casting and ground truth, background and
// obstacle shading, spot splatting, camera response (gain, noise, gamma, colour).
#include "activelight/sim/renderer.h"

#include "activelight/sim/rig.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace activelight::sim {

namespace {

constexpr int kLutSize = 1 << 14;
constexpr double kGainMin = 0.05;
constexpr double kGainMax = 4.5;
constexpr double kTargetMean = 0.12;       // auto-gain target, linear mean of the image
constexpr double kRefPeak = 0.6;           // pre-gain peak of a reference spot (see docs/sim.md)
constexpr double kFootprintClipM = 8.0;    // ground farther than this is drawn as haze
const cv::Vec3f kLaserBgr(0.03F, 0.06F, 1.0F);  // 630 nm on a Bayer CMOS: mostly red, some crosstalk
const cv::Vec3d kPivot(-0.3, 0.0, 0.15);        // rover frame point the rig shakes about

cv::Matx33d rotX(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    return {1, 0, 0, 0, c, -s, 0, s, c};
}
cv::Matx33d rotY(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d rotZ(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    return {c, -s, 0, s, c, 0, 0, 0, 1};
}

cv::Vec3f ambientColourBgr(Lighting l)
{
    switch (l) {
    case Lighting::Dark: return cv::Vec3f(1.0F, 1.0F, 1.0F) * 0.002F;
    case Lighting::Neon: return cv::Vec3f(1.05F, 1.05F, 0.92F) * 0.25F;
    case Lighting::Dusk: return cv::Vec3f(0.60F, 0.90F, 1.25F) * 0.08F;
    case Lighting::Daylight: return cv::Vec3f(1.0F, 1.0F, 1.0F) * 2.0F;
    }
    return {0.1F, 0.1F, 0.1F};
}

}  // namespace

double texelForWidth(int width)
{
    if (width <= 400) {
        return 0.004;
    }
    return width <= 800 ? 0.0025 : 0.002;
}

Renderer::Renderer(const Scenario& scenario)
    : scenario_(scenario), layout_(computeLayout(scenario)),
      vibration_(scenario.seed, scenario.vibration, surfaceModel(scenario.surface).roughnessM),
      speed_(scenario.speedKmh / 3.6), steering_(scenario.steeringDeg * M_PI / 180.0)
{
    gammaLut_.resize(kLutSize);
    for (int i = 0; i < kLutSize; ++i) {
        gammaLut_[static_cast<size_t>(i)] =
            cv::saturate_cast<uchar>(255.0 * std::pow(static_cast<double>(i) / (kLutSize - 1), 1.0 / 2.2));
    }
    linearLut_.resize(256);
    for (int i = 0; i < 256; ++i) {
        linearLut_[static_cast<size_t>(i)] = static_cast<float>(std::pow(i / 255.0, 2.2));
    }
    rebuildCamera();
}

void Renderer::setCamera(const CameraParams& camera)
{
    const bool sizeChanged = camera.width != scenario_.camera.width || camera.height != scenario_.camera.height;
    scenario_.camera = camera;
    if (sizeChanged) {
        rebuildCamera();
    }
}

void Renderer::setMotion(double speedMps, double steeringRad)
{
    speed_ = speedMps;
    steering_ = steeringRad;
}

void Renderer::advance(double dtS)
{
    if (!(dtS > 0.0)) {
        return;
    }
    prevPose_ = pose_;
    prevVib_ = vib_;
    advancePose(pose_, speed_, steering_, dtS);
    vibration_.advance(dtS, speed_);
    vib_ = {vibration_.pitch(), vibration_.roll(), vibration_.yaw(), vibration_.bounce()};
    time_ += dtS;
}

void Renderer::rebuildCamera()
{
    const int w = scenario_.camera.width, h = scenario_.camera.height;
    rig_ = buildRig(scenario_.rig, w, h);
    scene_ = std::make_unique<Scene>(scenario_, layout_, texelForWidth(w));
    rayX_.create(h, w, CV_32F);
    rayY_.create(h, w, CV_32F);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            // Invert the radial model by fixed-point iteration.
            const double xd = (x - rig_.cx) / rig_.fx, yd = (y - rig_.cy) / rig_.fy;
            double xu = xd, yu = yd;
            for (int k = 0; k < 12; ++k) {
                const double r2 = xu * xu + yu * yu;
                const double f = 1.0 + rig_.k1 * r2 + rig_.k2 * r2 * r2;
                xu = xd / f;
                yu = yd / f;
            }
            rayX_.at<float>(y, x) = static_cast<float>(xu);
            rayY_.at<float>(y, x) = static_cast<float>(yu);
        }
    }
    mapX_.create(h, w, CV_32F);
    mapY_.create(h, w, CV_32F);
    spots_ = cv::Mat::zeros(h, w, CV_32FC3);
    spotsDirty_ = cv::Rect();
    noiseBank_.clear();
    cv::RNG rng(0xA11CEULL + scenario_.seed);
    for (int k = 0; k < 3; ++k) {
        cv::Mat n(h + 64, w + 64, CV_32F);
        rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
        noiseBank_.push_back(n);
    }
    // Let the auto-gain settle on the first view, as a camera does before recording.
    gain_ = 1.0;
    const long savedFrame = frameIndex_;
    settling_ = true;
    for (int i = 0; i < 6; ++i) {
        (void)render();
    }
    settling_ = false;
    frameIndex_ = savedFrame;
}

Renderer::RigPose Renderer::rigPose(const RoverPose& pose, const std::array<double, 4>& vib) const
{
    const cv::Matx33d rz = rotZ(pose.yaw);
    const cv::Matx33d rv = rotZ(vib[2]) * rotY(vib[0]) * rotX(vib[1]);
    const cv::Vec3d base(pose.x, pose.y, vib[3]);
    auto toWorld = [&](const cv::Vec3d& p) { return base + rz * (kPivot + rv * (p - kPivot)); };
    RigPose rp;
    rp.beamRotation = rz * rv;
    rp.laser = toWorld(rig_.laserOrigin);
    rp.camera = toWorld(rig_.cameraPosition);
    rp.worldFromCamera = rz * rv * rig_.roverFromCamera;
    return rp;
}

bool Renderer::project(const RigPose& rp, const cv::Vec3d& world, cv::Point2d& px) const
{
    const cv::Vec3d c = rp.worldFromCamera.t() * (world - rp.camera);
    if (c[2] <= 1e-6) {
        return false;
    }
    const double xn = c[0] / c[2], yn = c[1] / c[2];
    const double r2 = xn * xn + yn * yn;
    const double f = 1.0 + rig_.k1 * r2 + rig_.k2 * r2 * r2;
    px = {rig_.fx * xn * f + rig_.cx, rig_.fy * yn * f + rig_.cy};
    return true;
}

cv::Rect Renderer::imageBounds(const RigPose& rp, const std::vector<cv::Vec3d>& corners) const
{
    const cv::Rect full(0, 0, rig_.width, rig_.height);
    int behind = 0;
    for (const auto& c : corners) {
        behind += (rp.worldFromCamera.t() * (c - rp.camera))[2] <= 1e-6 ? 1 : 0;
    }
    if (behind == static_cast<int>(corners.size())) {
        return {};  // entirely behind the camera
    }
    if (behind > 0) {
        return full;  // straddles the image plane: no safe hull from projections
    }
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto& c : corners) {
        cv::Point2d p;
        (void)project(rp, c, p);
        x0 = std::min(x0, p.x);
        y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x);
        y1 = std::max(y1, p.y);
    }
    if (rig_.k1 != 0.0 || rig_.k2 != 0.0) {
        return full;  // distortion may bend the hull outwards; be safe
    }
    const cv::Rect r(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1,
                     static_cast<int>(std::ceil(x1 - x0)) + 3, static_cast<int>(std::ceil(y1 - y0)) + 3);
    return r & full;
}

void Renderer::castBeams(const RigPose& rp, double timeS, std::vector<BeamSample>& out,
                         std::vector<RayHit>* hits) const
{
    const size_t n = rig_.beamDirections.size();
    out.assign(n, BeamSample{});
    if (hits) {
        hits->assign(n, RayHit{});
    }
    const cv::Vec2d heading(std::cos(pose_.yaw), std::sin(pose_.yaw));
    const double range = scenario_.rig.rangeM;
    for (size_t i = 0; i < n; ++i) {
        const cv::Vec3d d = rp.beamRotation * rig_.beamDirections[i];
        const RayHit h = scene_->castBeam(rp.laser, d, range, timeS);
        BeamSample& b = out[i];
        b.returned = h.hit;
        if (h.hit) {
            b.point = h.point;
            b.heightM = h.point[2];
            b.obstacle = std::abs(b.heightM) > kObstacleThresholdM;
            const cv::Vec3d toCam = rp.camera - h.point;
            cv::Point2d px;
            if (toCam.dot(h.normal) > 0.0 && project(rp, h.point, px) && px.x > -8 && px.y > -8 &&
                px.x < rig_.width + 8 && px.y < rig_.height + 8 &&
                !scene_->occluded(h.point + 1e-3 * h.normal, rp.camera, timeS)) {
                b.visible = true;
                b.pixel = px;
            }
        } else {
            const double t = d[2] < -1e-9 ? -rp.laser[2] / d[2] : range;
            b.point = rp.laser + t * d;
            b.heightM = -range;
            b.obstacle = true;
        }
        b.forwardM = (b.point[0] - pose_.x) * heading[0] + (b.point[1] - pose_.y) * heading[1];
        if (hits) {
            (*hits)[i] = h;
        }
    }
}

GroundTruth Renderer::truthFrom(const std::vector<BeamSample>& beams) const
{
    GroundTruth g;
    for (const auto& b : beams) {
        if (b.obstacle && (!g.distanceM || b.forwardM < *g.distanceM)) {
            g.obstacle = true;
            g.distanceM = b.forwardM;
            g.kind = b.heightM > 0.0 ? "positive" : "negative";
        }
    }
    return g;
}

void Renderer::ensureTerrain(const RigPose& rp)
{
    double x0 = 1e18, x1 = -1e18, y0 = 1e18, y1 = -1e18;
    auto add = [&](const cv::Vec3d& p) {
        x0 = std::min(x0, p[0]);
        x1 = std::max(x1, p[0]);
        y0 = std::min(y0, p[1]);
        y1 = std::max(y1, p[1]);
    };
    auto addRay = [&](const cv::Vec3d& o, const cv::Vec3d& d) {
        const double horiz = std::hypot(d[0], d[1]);
        double t = d[2] < -1e-6 ? -o[2] / d[2] : 1e18;
        if (t * horiz > kFootprintClipM) {
            t = horiz > 1e-9 ? kFootprintClipM / horiz : 0.0;
        }
        add(o + t * d);
    };
    const int w = rig_.width - 1, h = rig_.height - 1;
    const cv::Point pts[] = {{0, 0}, {w / 2, 0}, {w, 0}, {0, h / 2}, {w, h / 2}, {0, h}, {w / 2, h}, {w, h}};
    for (const auto& p : pts) {
        addRay(rp.camera, rp.worldFromCamera *
                              cv::Vec3d(rayX_.at<float>(p.y, p.x), rayY_.at<float>(p.y, p.x), 1.0));
    }
    const int n = rig_.rows * rig_.cols;
    for (int i : {0, rig_.cols - 1, n - rig_.cols, n - 1}) {
        addRay(rp.laser, rp.beamRotation * rig_.beamDirections[static_cast<size_t>(i)]);
    }
    const double dir = speed_ < 0.0 ? -1.0 : 1.0;
    scene_->terrain().ensure(x0, x1, y0, y1, dir * std::cos(pose_.yaw), dir * std::sin(pose_.yaw));
}

void Renderer::renderBackground(const RigPose& rp, cv::Mat& bg)
{
    const Terrain& terrain = scene_->terrain();
    const cv::Matx33f r = rp.worldFromCamera;
    const float cx = static_cast<float>(rp.camera[0]), cy = static_cast<float>(rp.camera[1]);
    const float cz = static_cast<float>(rp.camera[2]);
    const float inv = static_cast<float>(1.0 / terrain.texelM());
    const float ox = static_cast<float>(terrain.windowX0()), oy = static_cast<float>(terrain.windowY0());
    const float clip2 = static_cast<float>(kFootprintClipM * kFootprintClipM);
    for (int y = 0; y < rig_.height; ++y) {
        const float* xs = rayX_.ptr<float>(y);
        const float* ys = rayY_.ptr<float>(y);
        float* mx = mapX_.ptr<float>(y);
        float* my = mapY_.ptr<float>(y);
        for (int x = 0; x < rig_.width; ++x) {
            const float dx = r(0, 0) * xs[x] + r(0, 1) * ys[x] + r(0, 2);
            const float dy = r(1, 0) * xs[x] + r(1, 1) * ys[x] + r(1, 2);
            const float dz = r(2, 0) * xs[x] + r(2, 1) * ys[x] + r(2, 2);
            const float t = dz < -1e-6F ? -cz / dz : -1.0F;
            if (t < 0.0F || t * t * (dx * dx + dy * dy) > clip2) {
                mx[x] = -10.0F;
                my[x] = -10.0F;
                continue;
            }
            mx[x] = (cx + t * dx - ox) * inv - 0.5F;
            my[x] = (cy + t * dy - oy) * inv - 0.5F;
        }
    }
    const cv::Vec3f haze = terrain.model().baseBgr * (0.8F * Terrain::kAlbedoScale);
    cv::remap(terrain.texture(), bg, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(haze[0], haze[1], haze[2]));
}

void Renderer::overlayPrimitives(const RigPose& rp, double timeS)
{
    const cv::Vec3d light = cv::normalize(cv::Vec3d(-0.3, 0.5, 0.8));
    for (const Primitive& p : scene_->primitives()) {
        if (timeS + 1e-9 < p.appearS) {
            continue;
        }
        const double rad = 0.5 * std::hypot(p.size[0], p.size[1]) + 0.01;
        std::vector<cv::Vec3d> corners;
        for (int k = 0; k < 8; ++k) {
            corners.emplace_back(p.centre[0] + ((k & 1) ? rad : -rad), p.centre[1] + ((k & 2) ? rad : -rad),
                                 (k & 4) ? p.size[2] + 0.01 : 0.0);
        }
        const cv::Rect box = imageBounds(rp, corners);
        for (int y = box.y; y < box.y + box.height; ++y) {
            auto* row = bg_.ptr<cv::Vec3b>(y);
            for (int x = box.x; x < box.x + box.width; ++x) {
                const cv::Vec3d d = rp.worldFromCamera *
                                    cv::Vec3d(rayX_.at<float>(y, x), rayY_.at<float>(y, x), 1.0);
                double t = 0;
                cv::Vec3d n;
                if (!intersectPrimitive(p, rp.camera, d, 1e-3, 100.0, t, n)) {
                    continue;
                }
                const cv::Vec3d q = rp.camera + t * d;
                if (q[2] < 0.0) {
                    continue;  // the sunk base is hidden by the ground
                }
                const double grain = 0.94 + 0.12 * hashUnit(7, static_cast<std::int64_t>(std::floor(q[0] * 150)),
                                                            static_cast<std::int64_t>(std::floor(
                                                                (q[1] + q[2]) * 150)));
                const double shade = (0.35 + 0.65 * std::max(0.0, n.dot(light))) * grain;
                for (int c = 0; c < 3; ++c) {
                    row[x][c] = cv::saturate_cast<uchar>(p.albedoBgr[c] * shade * Terrain::kAlbedoScale);
                }
            }
        }
    }
}

void Renderer::overlayCells(const RigPose& rp)
{
    const Terrain& terrain = scene_->terrain();
    if (terrain.cells().empty()) {
        return;
    }
    const double wx0 = terrain.windowX0(), wy0 = terrain.windowY0();
    const double wx1 = wx0 + terrain.texture().cols * terrain.texelM();
    const double wy1 = wy0 + terrain.texture().rows * terrain.texelM();
    cv::Rect box;
    for (const auto& c : terrain.cells()) {
        const double x0 = std::max(c.x0, wx0), x1 = std::min(c.x1, wx1);
        const double y0 = std::max(c.y0, wy0), y1 = std::min(c.y1, wy1);
        if (x0 >= x1 || y0 >= y1) {
            continue;
        }
        std::vector<cv::Vec3d> corners;
        for (int k = 0; k < 8; ++k) {
            corners.emplace_back((k & 1) ? x1 : x0, (k & 2) ? y1 : y0, (k & 4) ? 0.0 : std::max(c.level, -2.0));
        }
        box |= imageBounds(rp, corners);
    }
    const cv::Vec3f base = terrain.model().baseBgr;
    for (int y = box.y; y < box.y + box.height; ++y) {
        auto* row = bg_.ptr<cv::Vec3b>(y);
        for (int x = box.x; x < box.x + box.width; ++x) {
            const cv::Vec3d d = rp.worldFromCamera * cv::Vec3d(rayX_.at<float>(y, x), rayY_.at<float>(y, x), 1.0);
            RayHit hit;
            if (!scene_->castCells(rp.camera, d, scenario_.rig.rangeM, hit)) {
                continue;
            }
            cv::Vec3f a;
            if (!hit.hit) {
                a = base * 0.03F;  // nothing below within sight: the void beyond the edge
            } else if (hit.normal[2] > 0.5) {
                const double depth = -hit.point[2];
                a = terrain.albedo(hit.point[0], hit.point[1]) *
                    static_cast<float>(std::clamp(std::exp(-1.8 * depth), 0.25, 1.0));
            } else {
                const double grain = hashUnit(11, static_cast<std::int64_t>(std::floor(hit.point[1] * 120)),
                                              static_cast<std::int64_t>(std::floor(hit.point[2] * 120)));
                a = base * static_cast<float>(0.45 + 0.15 * grain);
            }
            for (int c = 0; c < 3; ++c) {
                row[x][c] = cv::saturate_cast<uchar>(a[c] * Terrain::kAlbedoScale);
            }
        }
    }
}

void Renderer::splatSpots(const RigPose& rp, const std::vector<BeamSample>& beams,
                          const std::vector<RayHit>& hits, float weight, cv::RNG& rng)
{
    const double scale = rig_.width / 320.0;  // spot sizes are angular: pixels scale with resolution
    const double fxRef = rig_.fx / scale;
    const double power = scenario_.rig.laserPowerMw / 5.0;
    const cv::Mat& grainField = noiseBank_[2];
    const int gx = rng.uniform(0, 64), gy = rng.uniform(0, 64);
    float wx[64], wy[64];
    for (size_t i = 0; i < beams.size(); ++i) {
        const BeamSample& b = beams[i];
        if (!b.visible) {
            continue;
        }
        const RayHit& h = hits[i];
        const cv::Vec3d toCam = rp.camera - h.point;
        const double rc = cv::norm(toCam);
        const double cosV = std::max(0.02, h.normal.dot(toCam) / rc);
        const cv::Vec3d beamDir = rp.beamRotation * rig_.beamDirections[i];
        const double cosI = std::max(0.05, std::abs(h.normal.dot(beamDir)));
        const double rl = cv::norm(h.point - rp.laser);
        // Footprint: 2 mm aperture plus 2 mrad divergence (FWHM), stretched by oblique incidence.
        const double footprint = (0.002 + 0.002 * rl) / 2.355 * fxRef / rc *
                                 std::sqrt(std::clamp(cosV / cosI, 0.5, 4.0));
        const double sigmaRef = std::sqrt(0.45 * 0.45 + footprint * footprint);
        const double speckle = std::exp(0.2 * rng.gaussian(1.0));
        const double peak = kRefPeak * power * h.laserReflectance * (cosV / 0.5) * (9.0 / (rc * rc)) /
                            (sigmaRef * sigmaRef) * speckle * gain_ * weight;
        const double sigma = sigmaRef * scale;
        const double reach = sigma * std::sqrt(2.0 * std::log(std::max(peak, 0.004) / 0.002));
        const int rad = std::clamp(static_cast<int>(std::ceil(reach)), 1, 31);
        const int u0 = static_cast<int>(std::floor(b.pixel.x)), v0 = static_cast<int>(std::floor(b.pixel.y));
        const int xa = std::max(0, u0 - rad), xb = std::min(rig_.width - 1, u0 + rad + 1);
        const int ya = std::max(0, v0 - rad), yb = std::min(rig_.height - 1, v0 + rad + 1);
        if (xa > xb || ya > yb) {
            continue;
        }
        const double k = -0.5 / (sigma * sigma);
        for (int x = xa; x <= xb; ++x) {
            wx[x - xa] = static_cast<float>(std::exp(k * (x - b.pixel.x) * (x - b.pixel.x)));
        }
        for (int y = ya; y <= yb; ++y) {
            wy[y - ya] = static_cast<float>(peak * std::exp(k * (y - b.pixel.y) * (y - b.pixel.y)));
        }
        for (int y = ya; y <= yb; ++y) {
            auto* row = spots_.ptr<cv::Vec3f>(y);
            const float* grain = grainField.ptr<float>(y + gy) + gx;
            for (int x = xa; x <= xb; ++x) {
                const float v = wy[y - ya] * wx[x - xa] * (1.0F + 0.22F * grain[x]);
                row[x] += kLaserBgr * std::max(0.0F, v);
            }
        }
        spotsDirty_ |= cv::Rect(xa, ya, xb - xa + 1, yb - ya + 1);
    }
}

cv::Vec3f Renderer::ambientLight(cv::RNG& rng) const
{
    cv::Vec3f a = ambientColourBgr(scenario_.lighting);
    if (scenario_.lighting == Lighting::Neon) {
        // 100 Hz tube flicker sampled by an exposure not locked to the mains.
        a *= static_cast<float>(1.0 + 0.12 * std::sin(2.0 * M_PI * rng.uniform(0.0, 1.0)));
    }
    return a;
}

void Renderer::composite(const cv::Vec3f& ambient, cv::RNG& rng, cv::Mat& out)
{
    float bgLut[3][256];
    for (int c = 0; c < 3; ++c) {
        for (int v = 0; v < 256; ++v) {
            bgLut[c][v] = static_cast<float>(v / Terrain::kAlbedoScale * ambient[c] * gain_);
        }
    }
    // Sensor noise: read noise amplified by the gain plus shot noise of the
    // ambient signal, in linear units (the spots carry their own speckle).
    float sigmaLut[3][256];
    const double ns = scenario_.camera.noise;
    const double read = 0.0015 * gain_;
    for (int c = 0; c < 3; ++c) {
        for (int v = 0; v < 256; ++v) {
            sigmaLut[c][v] = static_cast<float>(ns * std::sqrt(read * read + bgLut[c][v] * gain_ * 0.0008));
        }
    }
    const int offs[3][2] = {{rng.uniform(0, 64), rng.uniform(0, 64)},
                            {rng.uniform(0, 64), rng.uniform(0, 64)},
                            {rng.uniform(0, 64), rng.uniform(0, 64)}};
    const int bank = rng.uniform(0, 2);
    const cv::Mat& noise = noiseBank_[static_cast<size_t>(bank)];
    const float top = static_cast<float>(kLutSize - 1);
    const int level = scenario_.camera.colourLevel;
    const float sat = level / 100.0F;
    // Reuse the last output buffer once the caller has let go of it. The
    // caller may release it on another thread (OpenCV's atomic decrement):
    // an acquire load orders its last reads before the writes below.
    const bool shared =
        out_.u != nullptr && std::atomic_ref<int>(out_.u->refcount).load(std::memory_order_acquire) > 1;
    if (out_.empty() || out_.size() != cv::Size(rig_.width, rig_.height) || shared) {
        out_ = cv::Mat(rig_.height, rig_.width, CV_8UC3);
    }
    out = out_;
    for (int y = 0; y < rig_.height; ++y) {
        const auto* bg = bg_.ptr<cv::Vec3b>(y);
        const auto* sp = spots_.ptr<cv::Vec3f>(y);
        auto* o = out.ptr<cv::Vec3b>(y);
        const float* n[3] = {noise.ptr<float>(y + offs[0][1]) + offs[0][0],
                             noise.ptr<float>(y + offs[1][1]) + offs[1][0],
                             noise.ptr<float>(y + offs[2][1]) + offs[2][0]};
        for (int x = 0; x < rig_.width; ++x) {
            for (int c = 0; c < 3; ++c) {
                const uchar b = bg[x][c];
                const float v = bgLut[c][b] + sp[x][c] + n[c][x] * sigmaLut[c][b];
                const int i = static_cast<int>(std::clamp(v, 0.0F, 1.0F) * top);
                o[x][c] = gammaLut_[static_cast<size_t>(i)];
            }
            if (level < 100) {
                const float luma = 0.114F * o[x][0] + 0.587F * o[x][1] + 0.299F * o[x][2];
                for (int c = 0; c < 3; ++c) {
                    o[x][c] = cv::saturate_cast<uchar>(luma + sat * (o[x][c] - luma));
                }
            }
        }
    }
}

void Renderer::updateGain(const cv::Mat& out)
{
    if (!scenario_.camera.autoGain && !settling_) {
        return;  // fixed gain: keep what the camera settled on before recording
    }
    double sum = 0.0;
    long count = 0;
    for (int y = 0; y < out.rows; y += 4) {
        const auto* row = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < out.cols; x += 4) {
            sum += linearLut_[row[x][0]] + linearLut_[row[x][1]] + linearLut_[row[x][2]];
            count += 3;
        }
    }
    const double mean = sum / std::max(1L, count);
    const double ratio = kTargetMean / std::max(mean, 1e-4);
    gain_ = std::clamp(gain_ * std::pow(ratio, 0.6), kGainMin, kGainMax);
}

bool FrameSequence::next(RenderedFrame& frame)
{
    if (index_ >= renderer_.layout().frames) {
        return false;
    }
    if (index_ > 0) {
        renderer_.advance(1.0 / renderer_.scenario().camera.fps);
    }
    RenderedFrame f = renderer_.render();
    if (struck_ && !f.truth.obstacle && !renderer_.scenario().durationS) {
        index_ = renderer_.layout().frames;
        return false;
    }
    struck_ = struck_ || f.truth.obstacle;
    ++index_;
    frame = std::move(f);
    return true;
}

RenderedFrame Renderer::render()
{
    RenderedFrame f;
    f.timeS = time_;
    f.gain = gain_;
    cv::RNG rng(0x9E3779B97F4AULL ^ (static_cast<std::uint64_t>(scenario_.seed) << 32) ^
                static_cast<std::uint64_t>(frameIndex_ * 2654435761LL));
    ++frameIndex_;
    const RigPose rp = rigPose(pose_, vib_);
    ensureTerrain(rp);
    std::vector<RayHit> hits;
    castBeams(rp, time_, f.beams, &hits);
    f.truth = truthFrom(f.beams);

    if (!spotsDirty_.empty()) {
        spots_(spotsDirty_).setTo(cv::Scalar::all(0));
        spotsDirty_ = cv::Rect();
    }
    renderBackground(rp, bg_);
    const bool blur = scenario_.camera.motionBlur && time_ > 0.0;
    if (blur) {
        // Exposure grows as the light falls (the camera lengthens it before adding gain).
        const double frameDt = 1.0 / scenario_.camera.fps;
        const double exposure = std::clamp(gain_ / kGainMax / 30.0, 1.0 / 2000.0, frameDt);
        constexpr int kSub = 4;
        auto lerpPose = [&](double s) {
            const double f0 = std::clamp(1.0 - s / frameDt, 0.0, 1.0);
            RoverPose p;
            p.x = prevPose_.x + f0 * (pose_.x - prevPose_.x);
            p.y = prevPose_.y + f0 * (pose_.y - prevPose_.y);
            p.yaw = prevPose_.yaw + f0 * (pose_.yaw - prevPose_.yaw);
            std::array<double, 4> v{};
            for (int k = 0; k < 4; ++k) {
                v[static_cast<size_t>(k)] = prevVib_[static_cast<size_t>(k)] +
                                            f0 * (vib_[static_cast<size_t>(k)] - prevVib_[static_cast<size_t>(k)]);
            }
            return rigPose(p, v);
        };
        renderBackground(lerpPose(exposure), bgBlur_);
        cv::addWeighted(bg_, 0.5, bgBlur_, 0.5, 0.0, bg_);
        for (int k = 0; k < kSub; ++k) {
            const RigPose sub = lerpPose(exposure * (k + 0.5) / kSub);
            std::vector<BeamSample> beams;
            std::vector<RayHit> subHits;
            castBeams(sub, time_, beams, &subHits);
            splatSpots(sub, beams, subHits, 1.0F / kSub, rng);
        }
    } else {
        splatSpots(rp, f.beams, hits, 1.0F, rng);
    }
    overlayCells(rp);
    overlayPrimitives(rp, time_);
    composite(ambientLight(rng), rng, f.bgr);
    updateGain(f.bgr);
    return f;
}

}  // namespace activelight::sim
