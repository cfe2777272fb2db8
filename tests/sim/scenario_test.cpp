// Scenario parsing: defaults, every key, and clear errors for bad files.
#include "activelight/sim/scenario.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

using namespace activelight;
using namespace activelight::sim;

namespace {

std::string errorOf(const std::string& yaml)
{
    auto s = parseScenario(yaml, "bad.yaml");
    return s ? std::string() : s.error();
}

}  // namespace

TEST(Scenario, ParsesEveryKey)
{
    auto s = parseScenario(R"(
name: t
surface: mud_rock
lighting: neon
seed: 7
duration_s: 3.5
calibration_frames: 5
vibration: 2
distractors: 3
tables: ["5", "6"]
camera: {resolution: 640x480, fps: 15, compression: 60, colour_level: 40, noise: 0.5, auto_gain: false, motion_blur: true}
rover: {speed_kmh: 8, steering_deg: -5}
obstacle: {type: cone, placement: left, distance_m: 6, lateral_m: 0.4, size_m: [0.3, 0.3, 0.5], colour: [1, 0.5, 0], yaw_deg: 10}
rig: {laser_x_m: 0.1, laser_height_m: 0.9, pattern_near_m: 1.8, pattern_far_m: 3.2, pattern_width_m: 1.2, rows: 10, cols: 12,
      camera_x_m: -0.3, camera_y_m: 0.1, camera_height_m: 1.5, camera_pitch_deg: 30, camera_yaw_deg: 1, camera_roll_deg: 2,
      hfov_deg: 40, k1: -0.1, k2: 0.01, laser_power_mw: 10, range_m: 12}
)",
                           "t.yaml");
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ(s->surface, Surface::MudRock);
    EXPECT_EQ(s->camera.width, 640);
    EXPECT_EQ(s->jpegQuality(), 40);
    EXPECT_FALSE(s->camera.autoGain);
    EXPECT_EQ(s->obstacle.type, ObstacleType::Cone);
    EXPECT_DOUBLE_EQ((*s->obstacle.colour)[1], 0.5);
    EXPECT_EQ(s->rig.cols, 12);
    EXPECT_DOUBLE_EQ(*s->rig.cameraPitchDeg, 30.0);
    // Serialising and parsing again gives the same scenario.
    auto again = parseScenario(scenarioToYaml(*s), "again.yaml");
    ASSERT_TRUE(again) << again.error();
    EXPECT_EQ(again->folderName(), s->folderName());
    EXPECT_EQ(again->toMetaJson(), s->toMetaJson());
}

TEST(Scenario, EmptyFileGivesDefaults)
{
    auto s = parseScenario("", "empty.yaml");
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ(s->camera.width, 320);
    EXPECT_EQ(s->jpegQuality(), 70);
    EXPECT_EQ(s->obstacle.type, ObstacleType::None);
}

TEST(Scenario, CompressionMapsToJpegQualityClampedAtOne)
{
    Scenario s;
    s.camera.compression = 0;
    EXPECT_EQ(s.jpegQuality(), 100);
    s.camera.compression = 100;
    EXPECT_EQ(s.jpegQuality(), 1);
}

TEST(Scenario, BadValuesNameTheKeyAndRange)
{
    EXPECT_NE(errorOf("surface: ice").find("key 'surface' must be one of: indoor, road, grass, sand, mud_rock"),
              std::string::npos);
    EXPECT_NE(errorOf("camera: {fps: 60}").find("key 'camera.fps' must be a number in [5, 30]"), std::string::npos);
    EXPECT_NE(errorOf("camera: {resolution: 800x600}").find("camera.resolution"), std::string::npos);
    EXPECT_NE(errorOf("camera: {compression: 101}").find("'camera.compression' must be an integer in [0, 100]"),
              std::string::npos);
    EXPECT_NE(errorOf("rover: {speed_kmh: fast}").find("rover.speed_kmh"), std::string::npos);
    EXPECT_NE(errorOf("obstacle: {size_m: [1, 2]}").find("obstacle.size_m"), std::string::npos);
    EXPECT_NE(errorOf("rig: {pattern_near_m: 3, pattern_far_m: 2}").find("rig.pattern_far_m"), std::string::npos);
    EXPECT_NE(errorOf("camera: 5").find("key 'camera' must be a mapping"), std::string::npos);
    EXPECT_NE(errorOf("[1, 2]").find("must be a YAML mapping"), std::string::npos);
    EXPECT_NE(errorOf("surface: [unclosed").find("not valid YAML"), std::string::npos);
    EXPECT_NE(errorOf("obstacle: {type: box}\nrover: {speed_kmh: 0}").find("duration_s"), std::string::npos);
}

TEST(Scenario, UnknownKeysAreErrors)
{
    EXPECT_NE(errorOf("surfce: road").find("key 'surfce' is not a known key"), std::string::npos);
    EXPECT_NE(errorOf("camera: {fsp: 5}").find("key 'camera.fsp' is not a known key"), std::string::npos);
    EXPECT_NE(errorOf("rig: {height: 1}").find("rig.height"), std::string::npos);
}

TEST(Scenario, FilesAreFoundByPathOrNameOnTheSearchPath)
{
    const std::string dir = ::testing::TempDir() + "/sim_scenarios";
    std::system(("mkdir -p " + dir).c_str());
    std::ofstream(dir + "/mine.yaml") << "surface: grass\n";
    ASSERT_EQ(setenv("ACTIVELIGHT_SCENARIO_PATH", ("/nonexistent:" + dir).c_str(), 1), 0);
    auto found = findScenarioFile("mine");
    ASSERT_TRUE(found) << found.error();
    auto s = loadScenario(*found);
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ(s->surface, Surface::Grass);
    EXPECT_EQ(s->name, "mine");
    unsetenv("ACTIVELIGHT_SCENARIO_PATH");
    EXPECT_TRUE(findScenarioFile("demo"));  // shipped in resources/scenarios
    auto missing = findScenarioFile("no_such_scenario");
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().find("no_such_scenario"), std::string::npos);
    EXPECT_FALSE(loadScenario(dir + "/absent.yaml"));
}

TEST(Scenario, ShippedScenariosAreValid)
{
    for (const char* name : {"demo", "box_indoor_dark", "precipice_sand_night"}) {
        auto path = findScenarioFile(name);
        ASSERT_TRUE(path) << path.error();
        auto s = loadScenario(*path);
        EXPECT_TRUE(s) << s.error();
    }
}

TEST(Scenario, NamesAndTablesMustBePlainUtf8Text)
{
    EXPECT_NE(errorOf(std::string("name: \"a\x85\"\n")).find("UTF-8"), std::string::npos);
    EXPECT_NE(errorOf("tables: [\"ok\", [nested]]\n").find("tables"), std::string::npos);
    EXPECT_NE(errorOf(std::string("tables: [\"\xff\"]\n")).find("tables"), std::string::npos);
    EXPECT_TRUE(parseScenario("name: \"caf\xc3\xa9\"\n", "ok.yaml").hasValue());
}

TEST(Scenario, NamesAndTablesNeedingQuotesRoundTrip)
{
    auto s = parseScenario("name: 'box #2: \"left\"'\ntables: ['5', 'a \\ b', 'say \"hi\"']\n",
                           "quoted.yaml");
    ASSERT_TRUE(s.hasValue()) << s.error();
    EXPECT_EQ(s->name, "box #2: \"left\"");
    auto again = parseScenario(scenarioToYaml(*s), "again.yaml");
    ASSERT_TRUE(again.hasValue()) << again.error();
    EXPECT_EQ(again->name, s->name);
    EXPECT_EQ(again->tables, s->tables);
    EXPECT_EQ(scenarioToYaml(*again), scenarioToYaml(*s));
}
