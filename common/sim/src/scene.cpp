// Scene layout from the scenario, primitive intersection and beam casting.
#include "activelight/sim/scene.h"

#include "activelight/sim/motion.h"

#include <algorithm>
#include <cmath>

namespace activelight::sim {

namespace {

constexpr double kSink = 0.05;        // primitives reach this far below z = 0 (no gap on rough ground)
constexpr double kRoughTop = 0.075;   // no ground roughness above this height

cv::Vec3d defaultSize(ObstacleType t)
{
    switch (t) {
    case ObstacleType::Box: return {0.4, 0.4, 0.3};
    case ObstacleType::Cylinder: return {0.3, 0.3, 0.4};
    case ObstacleType::Sphere: return {0.4, 0.4, 0.4};
    case ObstacleType::Cone: return {0.4, 0.4, 0.45};
    case ObstacleType::Wall: return {0.15, 2.5, 1.0};
    case ObstacleType::Tree: return {0.12, 0.12, 2.5};
    case ObstacleType::Trench: return {0.4, 3.0, 0.3};
    case ObstacleType::Downstairs: return {0.3, 3.0, 0.17};
    case ObstacleType::Precipice: return {1.0, 40.0, 1000.0};
    case ObstacleType::None: break;
    }
    return {0.0, 0.0, 0.0};
}

cv::Vec3f defaultColourBgr(ObstacleType t)
{
    switch (t) {
    case ObstacleType::Box: return {0.20F, 0.32F, 0.45F};       // cardboard
    case ObstacleType::Cylinder: return {0.52F, 0.50F, 0.50F};  // grey plastic
    case ObstacleType::Sphere: return {0.60F, 0.60F, 0.62F};
    case ObstacleType::Cone: return {0.08F, 0.30F, 0.75F};      // orange
    case ObstacleType::Wall: return {0.40F, 0.42F, 0.42F};      // concrete
    case ObstacleType::Tree: return {0.12F, 0.18F, 0.25F};      // bark
    default: return {0.3F, 0.3F, 0.3F};
    }
}

cv::Vec3d obstacleSize(const ObstacleParams& o)
{
    if (o.sizeM) {
        cv::Vec3d s((*o.sizeM)[0], (*o.sizeM)[1], (*o.sizeM)[2]);
        if (o.type == ObstacleType::Precipice) {
            s[2] = 1000.0;  // a precipice has no floor within range
        }
        return s;
    }
    return defaultSize(o.type);
}

bool isCellType(ObstacleType t)
{
    return t == ObstacleType::Trench || t == ObstacleType::Downstairs || t == ObstacleType::Precipice;
}

// Smallest root of a t^2 + b t + c in (tMin, tMax) passing `accept`.
template <typename F>
bool quadraticRoot(double a, double b, double c, double tMin, double tMax, F accept, double& t)
{
    if (std::abs(a) < 1e-12) {
        return false;
    }
    const double disc = b * b - 4 * a * c;
    if (disc < 0) {
        return false;
    }
    const double sq = std::sqrt(disc);
    double r[2] = {(-b - sq) / (2 * a), (-b + sq) / (2 * a)};
    if (r[0] > r[1]) {
        std::swap(r[0], r[1]);
    }
    for (double x : r) {
        if (x > tMin && x < tMax && accept(x)) {
            t = x;
            return true;
        }
    }
    return false;
}

bool hitBox(const cv::Vec3d& lo, const cv::Vec3d& hi, const cv::Vec3d& o, const cv::Vec3d& d, double tMin,
            double tMax, double& t, cv::Vec3d& n)
{
    double t0 = tMin, t1 = tMax;
    int axis = -1;
    double sign = 0;
    for (int k = 0; k < 3; ++k) {
        if (std::abs(d[k]) < 1e-12) {
            if (o[k] < lo[k] || o[k] > hi[k]) {
                return false;
            }
            continue;
        }
        double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
        double s = -1;
        if (a > b) {
            std::swap(a, b);
            s = 1;
        }
        if (a > t0) {
            t0 = a;
            axis = k;
            sign = s;
        }
        t1 = std::min(t1, b);
        if (t0 > t1) {
            return false;
        }
    }
    if (axis < 0) {
        return false;  // starts inside
    }
    t = t0;
    n = cv::Vec3d(0, 0, 0);
    n[axis] = sign;
    return true;
}

bool hitCylinder(double r, double zTop, const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax,
                 double& t, cv::Vec3d& n)
{
    bool found = false;
    double tc = 0;
    if (quadraticRoot(d[0] * d[0] + d[1] * d[1], 2 * (o[0] * d[0] + o[1] * d[1]),
                      o[0] * o[0] + o[1] * o[1] - r * r, tMin, tMax,
                      [&](double x) {
                          const double z = o[2] + x * d[2];
                          return z >= -kSink && z <= zTop;
                      },
                      tc)) {
        found = true;
        t = tc;
        const cv::Vec3d p = o + tc * d;
        n = cv::Vec3d(p[0], p[1], 0) / r;
    }
    if (std::abs(d[2]) > 1e-12) {
        const double tt = (zTop - o[2]) / d[2];
        const cv::Vec3d p = o + tt * d;
        if (tt > tMin && tt < tMax && (!found || tt < t) && p[0] * p[0] + p[1] * p[1] <= r * r) {
            t = tt;
            n = cv::Vec3d(0, 0, d[2] < 0 ? 1 : -1);
            found = true;
        }
    }
    return found;
}

bool hitCone(double r, double h, const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax, double& t,
             cv::Vec3d& n)
{
    const double k2 = (r / h) * (r / h);
    const double hz = h - o[2];
    const double a = d[0] * d[0] + d[1] * d[1] - k2 * d[2] * d[2];
    const double b = 2 * (o[0] * d[0] + o[1] * d[1] + k2 * hz * d[2]);
    const double c = o[0] * o[0] + o[1] * o[1] - k2 * hz * hz;
    if (!quadraticRoot(a, b, c, tMin, tMax,
                       [&](double x) {
                           const double z = o[2] + x * d[2];
                           return z >= -kSink && z <= h;
                       },
                       t)) {
        return false;
    }
    const cv::Vec3d p = o + t * d;
    n = cv::Vec3d(p[0], p[1], k2 * (h - p[2]));
    n /= cv::norm(n);
    return true;
}

}  // namespace

bool intersectPrimitive(const Primitive& p, const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax,
                        double& t, cv::Vec3d& normal)
{
    const double c = p.cosYaw, s = p.sinYaw;
    const cv::Vec3d rel = o - cv::Vec3d(p.centre[0], p.centre[1], 0.0);
    const cv::Vec3d ol(c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]);
    const cv::Vec3d dl(c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]);
    cv::Vec3d nl;
    bool ok = false;
    switch (p.type) {
    case ObstacleType::Box:
    case ObstacleType::Wall:
        ok = hitBox({-p.size[0] / 2, -p.size[1] / 2, -kSink}, {p.size[0] / 2, p.size[1] / 2, p.size[2]}, ol, dl,
                    tMin, tMax, t, nl);
        break;
    case ObstacleType::Cylinder:
    case ObstacleType::Tree:
        ok = hitCylinder(p.size[0] / 2, p.size[2], ol, dl, tMin, tMax, t, nl);
        break;
    case ObstacleType::Sphere: {
        const double r = p.size[0] / 2;
        const cv::Vec3d oc = ol - cv::Vec3d(0, 0, r - 0.01);
        ok = quadraticRoot(dl.dot(dl), 2 * oc.dot(dl), oc.dot(oc) - r * r, tMin, tMax,
                           [](double) { return true; }, t);
        if (ok) {
            nl = (oc + t * dl) / r;
        }
        break;
    }
    case ObstacleType::Cone:
        ok = hitCone(p.size[0] / 2, p.size[2], ol, dl, tMin, tMax, t, nl);
        break;
    default:
        break;
    }
    if (ok) {
        normal = cv::Vec3d(c * nl[0] - s * nl[1], s * nl[0] + c * nl[1], nl[2]);
    }
    return ok;
}

Layout computeLayout(const Scenario& s)
{
    Layout l;
    const double v = s.speedKmh / 3.6;
    const double fps = s.camera.fps;
    const auto& o = s.obstacle;
    const cv::Vec3d size = obstacleSize(o);
    // Seeded run-to-run variation of the "auto" placement, as between the thesis' repeated trials.
    const double jitterD = 0.4 * hashUnit(s.seed, 17, 1);
    const double jitterY = 0.06 * (hashUnit(s.seed, 17, 2) - 0.5);
    const double lead = (s.calibrationFrames + 4) / fps;  // pattern reaches the obstacle after this
    if (o.type == ObstacleType::None) {
        l.durationS = s.durationS.value_or(std::max(4.0, (s.calibrationFrames + 30) / fps));
    } else if (o.placement == Placement::Center || o.placement == Placement::Near) {
        l.appearS = (s.calibrationFrames + 3) / fps;
        l.obstacleDistanceM = o.distanceM.value_or(
            o.placement == Placement::Near ? s.rig.patternNear + 0.05
                                           : 0.5 * (s.rig.patternNear + s.rig.patternFar) - 0.5 * size[0]);
        l.lateralM = o.lateralM.value_or(jitterY);
        const double approach = v > 0.05 ? (l.obstacleDistanceM - 0.6) / v : 3.0;
        l.durationS = s.durationS.value_or(l.appearS + std::clamp(approach, 1.0, 30.0));
    } else {
        l.obstacleDistanceM = o.distanceM.value_or(std::max(5.0, s.rig.patternFar + v * lead + 0.5) + jitterD);
        const double side = isCellType(o.type) ? 0.0 : 0.30 + 0.5 * size[1];
        const double def = o.placement == Placement::Left ? side : o.placement == Placement::Right ? -side : 0.0;
        l.lateralM = o.lateralM.value_or(def + jitterY);
        l.durationS = s.durationS.value_or(v > 0.05 ? std::max(0.5, (l.obstacleDistanceM - 0.6) / v) : 4.0);
    }
    l.frames = std::clamp(static_cast<int>(std::floor(l.durationS * fps + 1e-9)) + 1, 1, 20000);
    return l;
}

Scene::Scene(const Scenario& s, const Layout& layout, double texelM)
    : terrain_(s.surface, s.seed, s.distractors, texelM)
{
    const auto& o = s.obstacle;
    if (o.type == ObstacleType::None) {
        return;
    }
    // Where the rover front is when the obstacle is placed (start, or appearance).
    RoverPose at;
    advancePose(at, s.speedKmh / 3.6, s.steeringDeg * M_PI / 180.0, layout.appearS);
    const double ch = std::cos(at.yaw), sh = std::sin(at.yaw);
    const cv::Vec3d size = obstacleSize(o);
    const double dx = layout.obstacleDistanceM, dy = layout.lateralM;
    if (isCellType(o.type)) {
        // Level cells are aligned with the world axes (the rover starts along +x).
        const double x0 = at.x + dx, yc = at.y + dy;
        const double y0 = yc - size[1] / 2, y1 = yc + size[1] / 2;
        std::vector<GroundCell> cells;
        if (o.type == ObstacleType::Trench) {
            cells.push_back({x0, x0 + size[0], y0, y1, -size[2]});
        } else if (o.type == ObstacleType::Downstairs) {
            constexpr int kSteps = 4;
            for (int k = 1; k <= kSteps; ++k) {
                const double xe = k == kSteps ? 1e6 : x0 + k * size[0];
                cells.push_back({x0 + (k - 1) * size[0], xe, y0, y1, -k * size[2]});
            }
        } else {
            cells.push_back({x0, 1e6, y0, y1, -size[2]});
        }
        terrain_.setCells(std::move(cells));
        return;
    }
    Primitive p;
    p.type = o.type;
    p.size = size;
    const double fwd = dx + size[0] / 2;  // near side at the given distance
    p.centre = cv::Vec2d(at.x + ch * fwd - sh * dy, at.y + sh * fwd + ch * dy);
    p.yaw = at.yaw + o.yawDeg * M_PI / 180.0;
    p.cosYaw = std::cos(p.yaw);
    p.sinYaw = std::sin(p.yaw);
    p.albedoBgr = o.colour ? cv::Vec3f(static_cast<float>((*o.colour)[2]), static_cast<float>((*o.colour)[1]),
                                       static_cast<float>((*o.colour)[0]))
                           : defaultColourBgr(o.type);
    p.appearS = layout.appearS;
    primitives_.push_back(p);
}

bool Scene::intersectPrimitives(const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax, double timeS,
                                RayHit& hit) const
{
    bool any = false;
    for (size_t i = 0; i < primitives_.size(); ++i) {
        const Primitive& p = primitives_[i];
        if (timeS + 1e-9 < p.appearS) {
            continue;
        }
        double t = 0;
        cv::Vec3d n;
        if (intersectPrimitive(p, o, d, tMin, tMax, t, n)) {
            tMax = t;
            any = true;
            hit.hit = true;
            hit.t = t;
            hit.point = o + t * d;
            hit.normal = n;
            hit.object = static_cast<int>(i);
            hit.albedoBgr = p.albedoBgr;
            hit.laserReflectance = p.albedoBgr[2];
        }
    }
    return any;
}

RayHit Scene::castBeam(const cv::Vec3d& o, const cv::Vec3d& d, double range, double timeS) const
{
    RayHit hit;
    intersectPrimitives(o, d, 1e-6, range, timeS, hit);
    if (d[2] >= -1e-6) {
        return hit;
    }
    const double tEnd = hit.hit ? hit.t : range;
    double t = std::max(0.0, (o[2] - kRoughTop) / -d[2]);
    auto gap = [&](double tt) {
        const cv::Vec3d p = o + tt * d;
        return p[2] - terrain_.height(p[0], p[1]);
    };
    double g = gap(t);
    double tPrev = t;
    while (g > 0.0) {
        tPrev = t;
        t += std::clamp(0.5 * g / -d[2], 0.004, 0.05);
        if (t >= tEnd) {
            return hit;
        }
        g = gap(t);
    }
    double lo = tPrev, hi = t;
    for (int i = 0; i < 14; ++i) {
        const double mid = 0.5 * (lo + hi);
        (gap(mid) > 0.0 ? lo : hi) = mid;
    }
    RayHit ground;
    ground.hit = true;
    ground.t = hi;
    ground.point = o + hi * d;
    const double x = ground.point[0], y = ground.point[1];
    constexpr double e = 0.01;
    const double hx = terrain_.height(x + e, y) - terrain_.height(x - e, y);
    const double hy = terrain_.height(x, y + e) - terrain_.height(x, y - e);
    cv::Vec3d n(-hx / (2 * e), -hy / (2 * e), 1.0);
    ground.normal = n / cv::norm(n);
    const SurfaceModel& m = terrain_.model();
    ground.albedoBgr = terrain_.albedo(x, y);
    const double base = m.baseBgr[2] + 1e-3;
    ground.laserReflectance = m.laserReflectance * std::clamp(ground.albedoBgr[2] / base, 0.3, 2.0);
    return ground;
}

bool Scene::occluded(const cv::Vec3d& p, const cv::Vec3d& eye, double timeS) const
{
    const cv::Vec3d seg = eye - p;
    const double len = cv::norm(seg);
    const cv::Vec3d d = seg / len;
    RayHit h;
    if (intersectPrimitives(p, d, 2e-3, len - 1e-3, timeS, h)) {
        return true;
    }
    for (double t = 0.01; t < len; t += 0.01) {
        const cv::Vec3d q = p + t * d;
        if (q[2] > kRoughTop) {
            break;
        }
        if (q[2] < terrain_.height(q[0], q[1]) - 0.003) {
            return true;
        }
    }
    return false;
}

bool Scene::castCells(const cv::Vec3d& o, const cv::Vec3d& d, double range, RayHit& hit) const
{
    const auto& cells = terrain_.cells();
    if (cells.empty() || d[2] >= -1e-9 || o[2] <= 0.0) {
        return false;
    }
    double t = -o[2] / d[2];
    auto cellAt = [&](const cv::Vec3d& q) -> int {
        int best = -1;
        for (size_t i = 0; i < cells.size(); ++i) {
            const auto& c = cells[i];
            if (q[0] >= c.x0 && q[0] < c.x1 && q[1] >= c.y0 && q[1] < c.y1 &&
                (best < 0 || c.level < cells[static_cast<size_t>(best)].level)) {
                best = static_cast<int>(i);
            }
        }
        return best;
    };
    int cell = cellAt(o + t * d);
    if (cell < 0) {
        return false;
    }
    hit = RayHit{};
    for (int guard = 0; guard < 16 && cell >= 0; ++guard) {
        const GroundCell& c = cells[static_cast<size_t>(cell)];
        const double tFloor = (c.level - o[2]) / d[2];
        double tExit = 1e18;
        int axis = -1;
        for (int k = 0; k < 2; ++k) {
            if (std::abs(d[k]) > 1e-12) {
                const double bound = d[k] > 0 ? (k == 0 ? c.x1 : c.y1) : (k == 0 ? c.x0 : c.y0);
                const double te = (bound - o[k]) / d[k];
                if (te > t && te < tExit) {
                    tExit = te;
                    axis = k;
                }
            }
        }
        if (tFloor <= tExit) {
            if (tFloor > range) {
                return true;  // void: nothing within range
            }
            hit.hit = true;
            hit.t = tFloor;
            hit.point = o + tFloor * d;
            hit.normal = {0, 0, 1};
            return true;
        }
        const cv::Vec3d q = o + tExit * d;
        cv::Vec3d beyond = q;
        beyond[axis] += d[axis] > 0 ? 1e-6 : -1e-6;
        const int next = cellAt(beyond);
        const double nextLevel = next < 0 ? 0.0 : cells[static_cast<size_t>(next)].level;
        if (q[2] < nextLevel) {
            hit.hit = true;
            hit.t = tExit;
            hit.point = q;
            hit.normal = {0, 0, 0};
            hit.normal[axis] = d[axis] > 0 ? -1 : 1;
            return true;
        }
        t = tExit;
        cell = next;
    }
    return true;
}

}  // namespace activelight::sim
