// Tests of terrain profile files: round trips, the shipped profiles, bad values.
#include "activelight/vision/detector.h"
#include "activelight/vision/profile.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace activelight::vision {
namespace {

Profile sample()
{
    Profile p;
    p.name = "test";
    p.description = "round trip";
    p.detectors["camshift"] = {{"segment.method", std::string("backproject")},
                               {"segment.hsv.hue_low", std::int64_t{160}},
                               {"camshift.size_change", 7.5},
                               {"camshift.min_size_change", 1.0},
                               {"vibration.meanshift", false}};
    p.detectors["template"] = {{"template.measure", std::string("sqdiff_normed")}};
    return p;
}

std::string tempPath(const std::string& name)
{
    return (std::filesystem::temp_directory_path() /
            ("activelight_profile_" + std::to_string(::getpid()) + "_" + name))
        .string();
}

TEST(Profile, RoundTripsThroughJsonAndYaml)
{
    for (const char* ext : {"json", "yaml"}) {
        SCOPED_TRACE(ext);
        const std::string path = tempPath(std::string("rt.") + ext);
        ASSERT_TRUE(saveProfile(sample(), path));
        auto loaded = loadProfile(path);
        ASSERT_TRUE(loaded) << loaded.error();
        EXPECT_EQ(loaded->name, "test");
        EXPECT_EQ(loaded->description, "round trip");
        EXPECT_EQ(loaded->detectors, sample().detectors);
        std::filesystem::remove(path);
    }
}

TEST(Profile, AppliesToItsDetectorOnly)
{
    auto d = createDetector("camshift");
    ASSERT_TRUE(d);
    EXPECT_TRUE(applyProfile(sample(), **d).empty());
    const auto values = (*d)->params();
    EXPECT_EQ(asString(values.at("segment.method")), "backproject");
    EXPECT_EQ(asInt(values.at("segment.hsv.hue_low")), 160);
    EXPECT_FALSE(asBool(values.at("vibration.meanshift")));
    auto f = createDetector("flow");
    ASSERT_TRUE(f);
    const auto before = (*f)->params();
    EXPECT_TRUE(applyProfile(sample(), **f).empty());
    EXPECT_EQ((*f)->params(), before);
}

TEST(Profile, BadValuesNameKeyAndRange)
{
    const std::string text = R"({"format": "activelight-profile", "version": 1,
        "detectors": {"camshift": {"segment.hsv.hue_low": 200, "camshift.tiles": 2.5}}})";
    auto p = parseProfile(text, "json", "bad.json");
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().find("bad.json"), std::string::npos);
    EXPECT_NE(p.error().find("segment.hsv.hue_low"), std::string::npos);
    EXPECT_NE(p.error().find("[0, 179]"), std::string::npos);
    EXPECT_NE(p.error().find("camshift.tiles"), std::string::npos);
}

TEST(Profile, RejectsUnknownDetectorsKeysAndLayouts)
{
    const auto err = [](const std::string& text, const char* format) {
        auto p = parseProfile(text, format, "x");
        return p ? std::string() : p.error();
    };
    EXPECT_NE(err(R"({"format":"activelight-profile","version":1,"detectors":{"nope":{}}})", "json")
                  .find("unknown detector"),
              std::string::npos);
    EXPECT_NE(err(R"({"format":"activelight-profile","version":1,"detectors":{"flow":{"flow.bogus":1}}})", "json")
                  .find("flow.bogus"),
              std::string::npos);
    EXPECT_NE(err(R"({"format":"other","version":1,"detectors":{}})", "json").find("format"),
              std::string::npos);
    EXPECT_NE(err("format: activelight-profile\nversion: 2\ndetectors: {}\n", "yaml").find("version"),
              std::string::npos);
    EXPECT_NE(err("{not json", "json").find("JSON"), std::string::npos);
    EXPECT_NE(err("format: [unclosed", "yaml"), "");
    EXPECT_NE(err(R"({"format":"activelight-profile","version":1,"detectors":{"flow":{"flow.levels":[1]}}})", "json")
                  .find("flow.levels"),
              std::string::npos);
}

TEST(Profile, NonTextJsonFieldsAreErrorsNamingTheKey)
{
    // json::value() throws for a type mismatch; these must be clear errors.
    for (const std::string key : {"format", "name", "description"}) {
        SCOPED_TRACE(key);
        std::string text = R"({"version": 1, "detectors": {}, )";
        if (key != "format") {
            text += R"("format": "activelight-profile", )";
        }
        text += "\"" + key + "\": [1]}";
        auto p = parseProfile(text, "json", "x.json");
        ASSERT_FALSE(p);
        EXPECT_NE(p.error().find("x.json"), std::string::npos) << p.error();
        EXPECT_NE(p.error().find("'" + key + "'"), std::string::npos) << p.error();
    }
}

TEST(Profile, NamesAndDescriptionsAreUtf8Text)
{
    const std::string head = "format: activelight-profile\nversion: 1\ndetectors: {}\n";
    auto latin1 = parseProfile(head + "name: \"sable\"\ndescription: d\xE9sert\n", "yaml", "x.yaml");
    ASSERT_FALSE(latin1);
    EXPECT_NE(latin1.error().find("x.yaml"), std::string::npos);
    EXPECT_NE(latin1.error().find("'description'"), std::string::npos) << latin1.error();
    auto control = parseProfile(head + "name: \"a\\x01b\"\n", "yaml", "x.yaml");
    ASSERT_FALSE(control);
    EXPECT_NE(control.error().find("'name'"), std::string::npos) << control.error();

    auto multiLine = parseProfile(head + "name: d\xC3\xA9sert\ndescription: \"two\\nlines\"\n", "yaml", "x.yaml");
    ASSERT_TRUE(multiLine) << multiLine.error();
    EXPECT_EQ(multiLine->name, "d\xC3\xA9sert");
    EXPECT_EQ(multiLine->description, "two\nlines");

    // A profile built in code with bytes that are not UTF-8 is an error, not a throw.
    Profile bad = sample();
    bad.name = "\xFF";
    EXPECT_FALSE(formatProfile(bad, "json"));
}

TEST(Profile, ReportsMissingAndMisnamedFiles)
{
    EXPECT_FALSE(loadProfile("/nonexistent/profile.yaml"));
    EXPECT_NE(loadProfile("profile.txt").error().find(".json, .yaml or .yml"), std::string::npos);
}

TEST(Profile, ShippedTerrainProfilesAreValid)
{
    for (const char* terrain : {"indoor", "road", "grass", "sand", "mud_rock"}) {
        SCOPED_TRACE(terrain);
        auto p = loadProfile(std::string(ACTIVELIGHT_PROFILES_DIR) + "/" + terrain + ".yaml");
        ASSERT_TRUE(p) << p.error();
        EXPECT_EQ(p->name, terrain);
        for (const char* det : {"camshift", "flow", "boundary", "template"}) {
            EXPECT_TRUE(p->detectors.count(det)) << det;
        }
    }
}

}  // namespace
}  // namespace activelight::vision
