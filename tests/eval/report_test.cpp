// buildReport/formatReport/reportJson: grouping by scenario, table membership,
// methods side by side, distance and dot height figures.
#include "activelight/eval/report.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace activelight::eval {
namespace {

// A clip of 10 frames (2 calibration), obstacle from frame 6 when `kind` is
// not "none"; each method flags the frames marked 'x' in its pattern.
ClipRun makeRun(const std::string& name, const std::string& scenario, const std::string& kind,
                const std::vector<std::string>& methodFlags, double ms = 1.0)
{
    ClipRun run;
    run.name = name;
    run.path = "/clips/" + name;
    run.meta.calibrationFrames = 2;
    run.meta.scenarioJson = scenario;
    for (int i = 0; i < 10; ++i) {
        media::LabelRow row;
        row.frame = i;
        row.tS = 0.2 * i;
        row.obstacle = kind != "none" && i >= 6;
        row.kind = row.obstacle ? kind : "none";
        run.labels.push_back(row);
    }
    for (const std::string& pattern : methodFlags) {
        std::vector<FrameOutcome> frames;
        for (const char c : pattern) {
            FrameOutcome frame;
            frame.obstacle = c == 'x';
            frame.kind = frame.obstacle ? kind : "none";
            frame.ms = ms;
            frames.push_back(frame);
        }
        run.outcomes.push_back(frames);
    }
    return run;
}

const DetectionTable& table(const Report& report, const std::string& key)
{
    for (const DetectionTable& t : report.detection) {
        if (t.key == key) {
            return t;
        }
    }
    throw std::runtime_error("no table " + key);
}

const GroupRow* row(const DetectionTable& t, const std::string& value)
{
    for (const GroupRow& r : t.rows) {
        if (r.value == value) {
            return &r;
        }
    }
    return nullptr;
}

std::vector<ClipRun> sampleRuns()
{
    return {
        makeRun("box", R"({"obstacle":"box","surface":"sand","speed_kmh":5})", "positive",
                {"......xxxx", ".........."}, 1.0),
        makeRun("cone", R"({"obstacle":"cone","surface":"sand","speed_kmh":10})", "positive",
                {"...x..xxxx", "......x..."}, 3.0),
        makeRun("trench", R"({"obstacle":"trench","surface":"grass","speed_kmh":5})", "negative",
                {"......x...", ".......x.."}, 2.0),
        makeRun("flat", R"({"obstacle":"none","surface":"sand","speed_kmh":5})", "none",
                {"..x.......", ".........."}, 4.0),
    };
}

TEST(Report, OverallCountsPerMethod)
{
    const auto runs = sampleRuns();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    EXPECT_EQ(report->overall.clips, 4);
    // a: box hit, cone early false alarm (miss), trench hit.
    EXPECT_EQ(report->overall.methods[0].attempts, 3);
    EXPECT_EQ(report->overall.methods[0].hits, 2);
    // b: cone and trench hit, box missed.
    EXPECT_EQ(report->overall.methods[1].hits, 2);
    // Clear frames scored: 3 per obstacle clip (grace excluded) + 8 for flat.
    EXPECT_EQ(report->overall.methods[0].scoredClearFrames, 17);
    EXPECT_EQ(report->overall.methods[0].falseAlarmFrames, 2);
    EXPECT_EQ(report->overall.methods[1].falseAlarmFrames, 0);
    EXPECT_EQ(report->overallLatency[0].frames, 40);
    EXPECT_DOUBLE_EQ(report->overallLatency[0].medianMs, 2.5);
    EXPECT_EQ(report->scores.size(), 4U);
}

TEST(Report, GroupsByScenarioKeys)
{
    const auto runs = sampleRuns();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    const DetectionTable& shapes = table(*report, "shape");
    ASSERT_EQ(shapes.rows.size(), 4U);
    EXPECT_EQ(shapes.rows[0].value, "box");
    EXPECT_EQ(row(shapes, "cone")->methods[0].hits, 0);
    EXPECT_EQ(row(shapes, "cone")->methods[1].hits, 1);
    const DetectionTable& types = table(*report, "type");
    ASSERT_NE(row(types, "positive"), nullptr);
    EXPECT_EQ(row(types, "positive")->clips, 2);
    EXPECT_EQ(row(types, "positive")->methods[0].attempts, 2);
    ASSERT_NE(row(types, "negative trench"), nullptr);
    ASSERT_NE(row(types, "none"), nullptr);
    const DetectionTable& speeds = table(*report, "speed");
    // Natural order: 5 before 10.
    ASSERT_GE(speeds.rows.size(), 3U);
    EXPECT_EQ(speeds.rows[0].value, "grass 5 km/h");
    EXPECT_EQ(speeds.rows[1].value, "sand 5 km/h");
    EXPECT_EQ(speeds.rows[2].value, "sand 10 km/h");
    const DetectionTable& compression = table(*report, "compression");
    ASSERT_EQ(compression.rows.size(), 1U);
    EXPECT_EQ(compression.rows[0].value, "30");  // 100 - default quality 70
    const DetectionTable& placement = table(*report, "placement");
    EXPECT_EQ(placement.rows[0].value, "unspecified");
}

TEST(Report, ClipsListingTablesOnlyCountThere)
{
    std::vector<ClipRun> runs = {
        makeRun("box", R"({"obstacle":"box","tables":["table5"]})", "positive", {"......xxxx"}),
        makeRun("cone", R"({"obstacle":"cone","tables":["Table 7", "speed"]})", "positive", {"......xxxx"}),
        makeRun("any", R"({"obstacle":"sphere"})", "positive", {"......xxxx"}),
    };
    auto report = buildReport({"a"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    const DetectionTable& shapes = table(*report, "shape");
    EXPECT_NE(row(shapes, "box"), nullptr);
    EXPECT_EQ(row(shapes, "cone"), nullptr);
    EXPECT_NE(row(shapes, "sphere"), nullptr);
    const DetectionTable& placement = table(*report, "placement");
    ASSERT_EQ(placement.rows.size(), 1U);
    EXPECT_EQ(placement.rows[0].clips, 2);  // cone and the clip without a list
    EXPECT_EQ(table(*report, "speed").rows[0].clips, 2);
    EXPECT_EQ(report->overall.clips, 3);
}

TEST(Report, ClearTableHoldsOnlyObstacleFreeClips)
{
    auto report = buildReport({"a", "b"}, sampleRuns());
    ASSERT_TRUE(report.hasValue());
    const DetectionTable& clear = table(*report, "clear");
    ASSERT_EQ(clear.rows.size(), 1U);
    EXPECT_EQ(clear.rows[0].value, "sand unspecified");
    EXPECT_EQ(clear.rows[0].clips, 1);
    EXPECT_EQ(clear.rows[0].methods[0].falseAlarmFrames, 1);
    EXPECT_EQ(clear.rows[0].methods[0].attempts, 0);
}

TEST(Report, LatencyTablesByResolutionAndFrameRate)
{
    std::vector<ClipRun> runs = sampleRuns();
    runs[0].meta.width = 640;
    runs[0].meta.height = 480;
    runs[1].meta.fps = 10;
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    const LatencyTable& resolution = report->latency[0];
    EXPECT_EQ(resolution.key, "resolution");
    ASSERT_EQ(resolution.rows.size(), 2U);
    EXPECT_EQ(resolution.rows[0].value, "320x240");
    EXPECT_EQ(resolution.rows[1].value, "640x480");
    EXPECT_DOUBLE_EQ(resolution.rows[1].methods[0].medianMs, 1.0);
    EXPECT_EQ(resolution.rows[0].methods[1].frames, 30);
    const LatencyTable& fps = report->latency[1];
    EXPECT_EQ(fps.rows[0].value, "5 fps");
    EXPECT_EQ(fps.rows[1].value, "10 fps");
    EXPECT_DOUBLE_EQ(fps.rows[1].methods[0].p99Ms, 3.0);
}

TEST(Report, TextShowsMethodsSideBySide)
{
    auto report = buildReport({"camshift", "template"}, sampleRuns());
    ASSERT_TRUE(report.hasValue());
    const std::string text = formatReport(*report);
    EXPECT_NE(text.find("camshift"), std::string::npos);
    EXPECT_NE(text.find("template"), std::string::npos);
    EXPECT_NE(text.find("Table 5"), std::string::npos);
    EXPECT_NE(text.find("Table 10"), std::string::npos);
    EXPECT_NE(text.find("0.67 2/3"), std::string::npos) << text;
}

TEST(Report, JsonCarriesTablesAndClipScores)
{
    const auto runs = sampleRuns();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue());
    const auto json = nlohmann::json::parse(reportJson(*report, runs));
    EXPECT_EQ(json["methods"], nlohmann::json({"a", "b"}));
    EXPECT_EQ(json["overall"]["methods"]["a"]["hits"], 2);
    EXPECT_EQ(json["clips"].size(), 4U);
    EXPECT_EQ(json["clips"][1]["methods"]["a"]["early_false_alarm"], true);
    EXPECT_EQ(json["clips"][0]["scenario"]["surface"], "sand");
    EXPECT_TRUE(json["clips"][3]["methods"]["a"]["hit"] == false);
    EXPECT_TRUE(json["detection_tables"].is_array());
}

TEST(Report, UncalibratedMethodsCountAsNoDetectionAndNoLatency)
{
    auto runs = sampleRuns();
    // Method b could not calibrate on the box clip: nothing flagged, not ready.
    runs[0].calibrationErrors = {"", "too few laser spots"};
    for (FrameOutcome& frame : runs[0].outcomes[1]) {
        frame.ready = false;
        frame.ms = 100.0;
    }
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    EXPECT_EQ(report->overall.methods[1].calibrationFailures, 1);
    EXPECT_EQ(report->overall.methods[0].calibrationFailures, 0);
    EXPECT_EQ(report->overall.methods[1].attempts, 3);
    EXPECT_EQ(report->overallLatency[1].frames, 30);
    EXPECT_LT(report->overallLatency[1].maxMs, 100.0);
    EXPECT_FALSE(report->scores[0][1].calibrated);
    const auto json = nlohmann::json::parse(reportJson(*report, runs));
    EXPECT_EQ(json["clips"][0]["methods"]["b"]["calibration_error"], "too few laser spots");
    EXPECT_TRUE(json["clips"][0]["methods"]["a"]["calibration_error"].is_null());
    EXPECT_NE(formatReport(*report).find("calibration failed"), std::string::npos);
}

TEST(Report, CalibrationModesAreCountedPerMethodAndGivenPerClip)
{
    auto runs = sampleRuns();
    runs[0].calibrationModes = {"spot_lattice", "reference"};
    runs[1].calibrationModes = {"weak_pattern", "reference"};
    runs[2].calibrationModes = {"spot_lattice", "none"};
    // runs[3] from a runner that did not say.
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    ASSERT_EQ(report->calibrationModes.size(), 2U);
    EXPECT_EQ(report->calibrationModes[0], (std::map<std::string, int>{{"spot_lattice", 2}, {"weak_pattern", 1}}));
    EXPECT_EQ(report->calibrationModes[1], (std::map<std::string, int>{{"none", 1}, {"reference", 2}}));
    const auto json = nlohmann::json::parse(reportJson(*report, runs));
    EXPECT_EQ(json["clips"][1]["methods"]["a"]["calibration_mode"], "weak_pattern");
    EXPECT_EQ(json["clips"][2]["methods"]["b"]["calibration_mode"], "none");
    EXPECT_TRUE(json["clips"][3]["methods"]["a"]["calibration_mode"].is_null());
    EXPECT_EQ(json["overall"]["methods"]["a"]["calibration_modes"]["spot_lattice"], 2);
    EXPECT_EQ(json["overall"]["methods"]["a"]["calibration_modes"]["weak_pattern"], 1);
    EXPECT_EQ(json["overall"]["methods"]["b"]["calibration_modes"]["reference"], 2);
    const std::string text = formatReport(*report);
    EXPECT_NE(text.find("calibrated as (clips per mode)"), std::string::npos) << text;
    EXPECT_NE(text.find("spot_lattice 2, weak_pattern 1"), std::string::npos) << text;
    EXPECT_NE(text.find("reference 2, none 1"), std::string::npos) << text;
}

TEST(Report, MismatchedResultsAreAnError)
{
    auto runs = sampleRuns();
    runs[2].outcomes.pop_back();
    EXPECT_FALSE(buildReport({"a", "b"}, runs).hasValue());
    runs = sampleRuns();
    runs[1].outcomes[0].pop_back();
    EXPECT_FALSE(buildReport({"a", "b"}, runs).hasValue());
}

// The sample runs with distances: obstacle frames 6..9 labelled 2.6, 2.4,
// 2.2, 2.0 m; method a estimates 0.1 m short on every flagged frame.
std::vector<ClipRun> runsWithDistances()
{
    std::vector<ClipRun> runs = sampleRuns();
    for (ClipRun& run : runs) {
        for (std::size_t i = 0; i < run.labels.size(); ++i) {
            if (run.labels[i].obstacle) {
                run.labels[i].distanceM = 2.6 - 0.2 * static_cast<double>(i - 6);
                if (run.outcomes[0][i].obstacle) {
                    run.outcomes[0][i].distanceM = *run.labels[i].distanceM - 0.1;
                }
            }
        }
    }
    return runs;
}

const DistanceRow* distanceRow(const std::vector<DistanceTable>& tables, const std::string& value)
{
    for (const DistanceRow& r : tables.at(0).rows) {
        if (r.value == value) {
            return &r;
        }
    }
    return nullptr;
}

TEST(Report, FirstFlagDistancesByRoverSpeedOverHitsOnly)
{
    const auto runs = runsWithDistances();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    // a: box first flagged at frame 6 (2.6 m), trench at 6 (2.6 m); the cone
    // is a miss (early false alarm) and not counted. b: cone at 6 (2.6 m),
    // trench at 7 (2.4 m); box missed.
    EXPECT_EQ(report->overallFlagDistance[0].samples, 2);
    EXPECT_DOUBLE_EQ(report->overallFlagDistance[0].minM, 2.6);
    EXPECT_EQ(report->overallFlagDistance[1].samples, 2);
    EXPECT_NEAR(report->overallFlagDistance[1].minM, 2.4, 1e-12);
    const DistanceRow* five = distanceRow(report->flagDistance, "5 km/h");
    ASSERT_NE(five, nullptr);
    EXPECT_EQ(five->clips, 2);  // box and trench; the clear run is left out
    EXPECT_EQ(five->methods[1].samples, 1);
    EXPECT_NEAR(five->methods[1].medianM, 2.4, 1e-12);
    const DistanceRow* ten = distanceRow(report->flagDistance, "10 km/h");
    ASSERT_NE(ten, nullptr);
    EXPECT_EQ(ten->methods[0].samples, 0);
    EXPECT_EQ(ten->methods[1].samples, 1);
    EXPECT_EQ(report->flagDistance[0].rows.size(), 2U);
}

TEST(Report, DistanceErrorsOverFlaggedFramesAndFirstFlags)
{
    const auto runs = runsWithDistances();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    // a flags 4 box, 4 cone and 1 trench obstacle frames, each 0.1 m short;
    // b gives no distances.
    EXPECT_EQ(report->overallDistanceError[0].samples, 9);
    EXPECT_NEAR(report->overallDistanceError[0].medianM, 0.1, 1e-9);
    EXPECT_EQ(report->overallDistanceError[1].samples, 0);
    // First flags of hits only: box and trench.
    EXPECT_EQ(report->overallFirstFlagError[0].samples, 2);
    EXPECT_NEAR(report->overallFirstFlagError[0].maxM, 0.1, 1e-9);
    const DistanceRow* negative = distanceRow(report->distanceError, "negative trench");
    ASSERT_NE(negative, nullptr);
    EXPECT_EQ(negative->methods[0].samples, 1);
    EXPECT_EQ(distanceRow(report->distanceError, "none"), nullptr);
    EXPECT_EQ(distanceRow(report->firstFlagError, "positive")->methods[0].samples, 1);

    const std::string text = formatReport(*report);
    EXPECT_NE(text.find("2.60 / 2.60 (2)"), std::string::npos) << text;
    EXPECT_NE(text.find("0.100 / 0.100 (9)"), std::string::npos) << text;
    const auto json = nlohmann::json::parse(reportJson(*report, runs));
    EXPECT_EQ(json["overall"]["methods"]["a"]["distance_error"]["samples"], 9);
    EXPECT_TRUE(json["overall"]["methods"]["b"]["distance_error"]["median_m"].is_null());
    EXPECT_DOUBLE_EQ(json["clips"][0]["methods"]["a"]["first_detection_distance_m"].get<double>(), 2.6);
    EXPECT_NEAR(json["clips"][0]["methods"]["a"]["first_detection_distance_error_m"].get<double>(), 0.1, 1e-9);
    EXPECT_TRUE(json["clips"][0]["methods"]["b"]["first_detection_distance_m"].is_null());
    EXPECT_EQ(json["clips"][1]["methods"]["a"]["distance_error"]["samples"], 4);
    EXPECT_TRUE(json["first_detection_distance_tables"].is_array());
    EXPECT_TRUE(json["distance_error_tables"].is_array());
}

// Method a measures metric dot heights on every frame (each dot 2.5 m ahead
// reading the given millimetres), method b normalised heights on the floor
// clip and none elsewhere.
std::vector<ClipRun> runsWithHeights()
{
    std::vector<ClipRun> runs = {
        makeRun("floor", R"({"obstacle":"none","surface":"indoor","lighting":"dark"})", "none",
                {"..........", ".........."}),
        makeRun("stones", R"({"obstacle":"none","surface":"mud_rock","lighting":"dark"})", "none",
                {"..........", ".........."}),
        makeRun("box", R"({"obstacle":"box","surface":"indoor","lighting":"dark"})", "positive",
                {"......xxxx", "......xxxx"}),
    };
    const std::vector<std::vector<float>> readings = {{0.002F, -0.002F}, {0.010F}, {0.004F}};
    for (std::size_t clip = 0; clip < runs.size(); ++clip) {
        for (FrameOutcome& frame : runs[clip].outcomes[0]) {
            frame.dotHeights = DotHeights::Metric;
            for (const float height : readings[clip]) {
                frame.foundDots.push_back({height, 2.5F});
            }
        }
    }
    for (FrameOutcome& frame : runs[0].outcomes[1]) {
        frame.dotHeights = DotHeights::Normalised;
        frame.foundDots.clear();
    }
    return runs;
}

const HeightRow* heightRow(const Report& report, const std::string& value)
{
    for (const HeightRow& r : report.height) {
        if (r.value == value) {
            return &r;
        }
    }
    return nullptr;
}

TEST(Report, DotHeightsOnClearFramesBySurfaceAndLightingWithReliefApart)
{
    const auto runs = runsWithHeights();
    auto report = buildReport({"a", "b"}, runs);
    ASSERT_TRUE(report.hasValue()) << report.error();
    // Floor: frames 2..9, two dots each; stones: 8 frames, one dot; box:
    // frames 2..4 before its grace frame, one dot.
    EXPECT_EQ(report->overallHeight[0].samples, 16 + 8 + 3);
    EXPECT_EQ(report->overallHeight[0].frames, 8 + 8 + 3);
    const HeightStats& flat = report->heightWithoutRelief[0];
    EXPECT_EQ(flat.samples, 19);
    EXPECT_NEAR(flat.rmsM, 0.001 * std::sqrt((16.0 * 4.0 + 3.0 * 16.0) / 19.0), 1e-6);
    EXPECT_NEAR(flat.biasM, 0.001 * 12.0 / 19.0, 1e-6);
    EXPECT_NEAR(flat.medianAbsM, 0.002, 1e-6);
    EXPECT_NEAR(flat.p95AbsM, 0.004, 1e-6);
    const HeightRow* indoor = heightRow(*report, "indoor dark");
    const HeightRow* stones = heightRow(*report, "mud_rock dark");
    ASSERT_NE(indoor, nullptr);
    ASSERT_NE(stones, nullptr);
    EXPECT_EQ(report->height.size(), 2U);
    EXPECT_EQ(indoor->clips, 2);
    EXPECT_FALSE(indoor->relief);
    EXPECT_TRUE(stones->relief);
    EXPECT_NEAR(stones->methods[0].rmsM, 0.010, 1e-6);
    EXPECT_NEAR(indoor->methods[0].rmsM, flat.rmsM, 1e-12);
    EXPECT_EQ(report->overallHeight[1].heights, DotHeights::Normalised);
    EXPECT_EQ(report->overallHeight[1].samples, 0);
    EXPECT_EQ(stones->methods[1].heights, DotHeights::None);
    EXPECT_NEAR(report->heights[1][0].rmsM, 0.010, 1e-6);  // per clip

    const std::string text = formatReport(*report);
    EXPECT_NE(text.find("Height error of the found dots 2-3 m ahead on clear frames"), std::string::npos) << text;
    EXPECT_NE(text.find("mud_rock dark *"), std::string::npos) << text;
    EXPECT_NE(text.find("* includes real relief"), std::string::npos) << text;
    EXPECT_NE(text.find("10.0 / 10.0 / 10.0 / +10.0 (8, 100.0 %)"), std::string::npos) << text;
    EXPECT_NE(text.find("not metric"), std::string::npos) << text;
    EXPECT_NE(text.find("no dot heights"), std::string::npos) << text;
    EXPECT_NE(text.find("height mm rms/p95, flat"), std::string::npos) << text;

    const auto json = nlohmann::json::parse(reportJson(*report, runs));
    const auto& heights = json["height_error"];
    EXPECT_DOUBLE_EQ(heights["band_m"]["near"].get<double>(), 2.0);
    EXPECT_DOUBLE_EQ(heights["band_m"]["far"].get<double>(), 3.0);
    EXPECT_EQ(heights["relief_surfaces"], nlohmann::json({"grass", "mud_rock", "sand"}));
    EXPECT_EQ(heights["overall"]["a"]["samples"], 27);
    EXPECT_EQ(heights["overall"]["a"]["band_dots"], 27);
    EXPECT_DOUBLE_EQ(heights["overall"]["a"]["coverage"].get<double>(), 1.0);
    EXPECT_EQ(heights["overall"]["a"]["heights"], "metric");
    EXPECT_EQ(heights["overall"]["b"]["heights"], "normalised");
    EXPECT_TRUE(heights["overall"]["b"]["rms_m"].is_null());
    EXPECT_NEAR(heights["without_relief"]["a"]["rms_m"].get<double>(), flat.rmsM, 1e-9);
    ASSERT_EQ(heights["rows"].size(), 2U);
    EXPECT_EQ(heights["rows"][1]["value"], "mud_rock dark");
    EXPECT_EQ(heights["rows"][1]["relief"], true);
    EXPECT_NEAR(json["clips"][1]["methods"]["a"]["height_error"]["rms_m"].get<double>(), 0.010, 1e-6);
    EXPECT_EQ(json["clips"][2]["methods"]["a"]["height_error"]["frames"], 3);
}

TEST(Report, HeightBandAndReliefSurfacesAreOptions)
{
    const auto runs = runsWithHeights();
    ReportOptions options;
    options.reliefSurfaces.clear();
    auto report = buildReport({"a", "b"}, runs, options);
    ASSERT_TRUE(report.hasValue()) << report.error();
    EXPECT_EQ(report->heightWithoutRelief[0].samples, report->overallHeight[0].samples);
    EXPECT_FALSE(heightRow(*report, "mud_rock dark")->relief);
    EXPECT_EQ(formatReport(*report).find("* includes real relief"), std::string::npos);
    // No dot within 2.6-3 m.
    options.heightBand = {2.6, 3.0};
    report = buildReport({"a", "b"}, runs, options);
    ASSERT_TRUE(report.hasValue());
    EXPECT_EQ(report->overallHeight[0].heights, DotHeights::Metric);
    EXPECT_EQ(report->overallHeight[0].samples, 0);
    const std::string text = formatReport(*report);
    EXPECT_NE(text.find("found dots 2.6-3 m ahead"), std::string::npos) << text;
    EXPECT_NE(text.find("no dot in the band"), std::string::npos) << text;
}

}  // namespace
}  // namespace activelight::eval
