// The simulated world of one scenario: terrain, obstacle primitives placed per
// the scenario's placement rules, analytic ray intersection and beam casting.
#pragma once

#include "activelight/sim/scenario.h"
#include "activelight/sim/terrain.h"

#include <opencv2/core/matx.hpp>

#include <memory>
#include <vector>

namespace activelight::sim {

// A solid obstacle standing on the ground (box, cylinder, sphere, cone, wall, tree).
struct Primitive {
    ObstacleType type = ObstacleType::Box;
    cv::Vec2d centre;         // world x, y of the footprint centre
    cv::Vec3d size;           // x extent, y extent, height (metres); diameters for round shapes
    double yaw = 0.0;         // radians
    double cosYaw = 1.0;      // cached cos/sin of yaw
    double sinYaw = 0.0;
    cv::Vec3f albedoBgr;      // linear
    double appearS = 0.0;     // present from this simulated time on
};

struct RayHit {
    bool hit = false;
    double t = 0.0;
    cv::Vec3d point;
    cv::Vec3d normal{0, 0, 1};
    int object = -1;          // primitive index, -1 for the ground
    cv::Vec3f albedoBgr;      // linear albedo at the hit
    double laserReflectance = 0.0;
};

// Where and when things are: resolved from the scenario's "auto" values.
struct Layout {
    double obstacleDistanceM = 0.0;  // rover front (at the start, or at appearance) to the obstacle's near side
    double lateralM = 0.0;
    double appearS = 0.0;            // 0 unless placement is center/near
    double durationS = 0.0;
    int frames = 0;
};
Layout computeLayout(const Scenario& s);

class Scene {
public:
    // texelM: ground texture sample spacing for the camera resolution.
    Scene(const Scenario& s, const Layout& layout, double texelM);

    Terrain& terrain() { return terrain_; }
    const Terrain& terrain() const { return terrain_; }
    const std::vector<Primitive>& primitives() const { return primitives_; }

    // Nearest obstacle primitive hit with t in (tMin, tMax); only primitives present at `timeS`.
    bool intersectPrimitives(const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax, double timeS,
                             RayHit& hit) const;
    // A laser beam: primitives and the rough ground (incl. trench/stairs/precipice) within `range`.
    RayHit castBeam(const cv::Vec3d& o, const cv::Vec3d& d, double range, double timeS) const;
    // True when something blocks the straight line from `p` to `eye`.
    bool occluded(const cv::Vec3d& p, const cv::Vec3d& eye, double timeS) const;
    // Camera ray against the level cells (flat levels): returns false when the
    // ray crosses z = 0 outside every cell. On true, `hit.hit` false means the
    // ray finds no surface (precipice void).
    bool castCells(const cv::Vec3d& o, const cv::Vec3d& d, double range, RayHit& hit) const;

private:
    Terrain terrain_;
    std::vector<Primitive> primitives_;
};

// Intersection of a ray with one primitive (world frame); nearest t in (tMin, tMax).
bool intersectPrimitive(const Primitive& p, const cv::Vec3d& o, const cv::Vec3d& d, double tMin, double tMax,
                        double& t, cv::Vec3d& normal);

}  // namespace activelight::sim
