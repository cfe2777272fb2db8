// Scenario description (YAML): world, rig, camera, motion and obstacle of one
// simulated run, with validation that names the bad key and its allowed range.
#pragma once

#include "activelight/base/status.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace activelight::sim {

enum class Surface { Indoor, Road, Grass, Sand, MudRock };
enum class Lighting { Dark, Neon, Dusk, Daylight };
enum class ObstacleType { None, Box, Cylinder, Sphere, Cone, Wall, Tree, Trench, Downstairs, Precipice };
enum class Placement { Front, Left, Right, Center, Near };

const char* toString(Surface s);
const char* toString(Lighting l);
const char* toString(ObstacleType t);
const char* toString(Placement p);
// "positive" for raised obstacles, "negative" for trench/downstairs/precipice, "none".
const char* obstacleKind(ObstacleType t);

// Laser/camera mounting. Rover frame: origin on the ground below the centre of
// the rover's front edge, x forward, y left, z up, metres.
struct RigParams {
    double laserX = 0.0;          // m, laser origin
    double laserHeight = 1.0;     // m
    double patternNear = 2.0;     // m, flat-ground distance of the nearest row from the rover front
    double patternFar = 3.0;      // m, of the farthest row
    double patternWidth = 1.0;    // m, width across the pattern centre on flat ground
    int rows = 20;
    int cols = 20;
    double cameraX = 0.0;         // m (mast right above the laser: 0.4 m vertical baseline)
    double cameraY = 0.0;         // m
    double cameraHeight = 1.4;    // m
    std::optional<double> cameraPitchDeg;  // down positive; default: aims at the pattern centre
    double cameraYawDeg = 0.0;    // left positive
    double cameraRollDeg = 0.0;
    std::optional<double> hfovDeg;  // default: the pattern fills ~85% of the image width
    double k1 = 0.0;
    double k2 = 0.0;
    double laserPowerMw = 5.0;
    double rangeM = 10.0;         // beyond this a beam gives no return
};

struct CameraParams {
    int width = 320;
    int height = 240;
    double fps = 5.0;
    int compression = 30;      // Axis 0-100; JPEG quality = max(1, 100 - compression)
    int colourLevel = 100;     // 0-100
    double noise = 1.0;        // sensor noise scale
    bool autoGain = true;
    bool motionBlur = false;
};

struct ObstacleParams {
    ObstacleType type = ObstacleType::None;
    Placement placement = Placement::Front;
    std::optional<double> distanceM;   // start distance, rover front to the obstacle's near side
    std::optional<double> lateralM;    // left positive; default from placement
    std::optional<std::array<double, 3>> sizeM;   // type-specific, see docs/sim.md
    std::optional<std::array<double, 3>> colour;  // albedo r, g, b in [0, 1]
    double yawDeg = 0.0;
};

struct Scenario {
    std::string name = "scenario";
    Surface surface = Surface::Indoor;
    Lighting lighting = Lighting::Dark;
    unsigned seed = 1;
    std::optional<double> durationS;   // default: until the rover is 0.6 m from the obstacle
    int calibrationFrames = 10;
    double vibration = 1.0;            // scale of the rig's jitter
    double distractors = 0.0;          // red-ish stones/leaves per 10 m^2
    double speedKmh = 5.0;
    double steeringDeg = 0.0;
    CameraParams camera;
    ObstacleParams obstacle;
    RigParams rig;
    std::vector<std::string> tables;   // thesis tables this run belongs to (informative)

    // Axis compression to JPEG quality (documented in docs/sim.md).
    int jpegQuality() const;
    std::string resolution() const;    // "320x240"
    // The meta.json "scenario" object (flat JSON).
    std::string toMetaJson() const;
    // A readable folder name, unique over the matrix' scenarios.
    std::string folderName() const;
};

// Parses YAML text. `source` names the file in errors.
Expected<Scenario> parseScenario(const std::string& yamlText, const std::string& source);
Expected<Scenario> loadScenario(const std::string& path);
// Serialises all keys (round-trips through parseScenario).
std::string scenarioToYaml(const Scenario& s);
// A file path, else <name>.yaml in ACTIVELIGHT_SCENARIO_PATH (':'-separated),
// else in the installed / source resources/scenarios folder.
Expected<std::string> findScenarioFile(const std::string& nameOrPath);

}  // namespace activelight::sim
