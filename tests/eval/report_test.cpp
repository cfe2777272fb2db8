// buildReport/formatReport/reportJson: grouping by scenario, table membership,
// methods side by side.
#include "activelight/eval/report.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

TEST(Report, MismatchedResultsAreAnError)
{
    auto runs = sampleRuns();
    runs[2].outcomes.pop_back();
    EXPECT_FALSE(buildReport({"a", "b"}, runs).hasValue());
    runs = sampleRuns();
    runs[1].outcomes[0].pop_back();
    EXPECT_FALSE(buildReport({"a", "b"}, runs).hasValue());
}

}  // namespace
}  // namespace activelight::eval
