// meta.json reading, writing and validation.
#include "media_test_util.h"

#include <gtest/gtest.h>

namespace activelight::media {
namespace {

using testing::TempDir;
using testing::writeFile;

void expectErrorMentions(const std::string& error, const std::vector<std::string>& parts)
{
    for (const auto& part : parts) {
        EXPECT_NE(error.find(part), std::string::npos) << "'" << part << "' missing from: " << error;
    }
}

TEST(ClipMeta, RoundTripKeepsScenarioAndUnknownKeys)
{
    TempDir tmp;
    ClipMeta meta;
    meta.fps = 7.5;
    meta.width = 640;
    meta.height = 480;
    meta.calibrationFrames = 4;
    meta.jpegQuality = 30;
    meta.colourLevel = 10;
    meta.scenarioJson = R"({"surface":"sand","speed_kmh":5})";
    meta.extraJson = R"({"camera":"axis212","rig":"rig.json"})";
    ASSERT_TRUE(writeMeta(meta, tmp.sub("meta.json")).isOk());
    auto read = readMeta(tmp.sub("meta.json"));
    ASSERT_TRUE(read.hasValue()) << read.error();
    EXPECT_DOUBLE_EQ(read->fps, 7.5);
    EXPECT_EQ(read->width, 640);
    EXPECT_EQ(read->height, 480);
    EXPECT_EQ(read->calibrationFrames, 4);
    EXPECT_EQ(read->jpegQuality, 30);
    EXPECT_EQ(read->colourLevel, 10);
    EXPECT_EQ(read->scenarioJson, R"({"speed_kmh":5,"surface":"sand"})");
    EXPECT_EQ(read->extraJson, R"({"camera":"axis212","rig":"rig.json"})");
}

TEST(ClipMeta, WritesIntegralFrameRateAsInteger)
{
    TempDir tmp;
    ASSERT_TRUE(writeMeta(ClipMeta{}, tmp.sub("meta.json")).isOk());
    EXPECT_NE(testing::readFile(tmp.sub("meta.json")).find("\"fps\": 5,"), std::string::npos);
}

TEST(ClipMeta, ReadsTheSpecExample)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"), R"({
  "fps": 5, "width": 320, "height": 240, "calibration_frames": 10,
  "jpeg_quality": 70, "colour_level": 100,
  "scenario": { "surface": "sand", "lighting": "dark", "obstacle": "box",
                "placement": "front", "speed_kmh": 5, "seed": 1 } })");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_TRUE(meta.hasValue()) << meta.error();
    EXPECT_EQ(meta->calibrationFrames, 10);
    EXPECT_NE(meta->scenarioJson.find("\"lighting\":\"dark\""), std::string::npos);
}

TEST(ClipMeta, OptionalKeysTakeDefaults)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"), R"({"fps": 10, "width": 320, "height": 240, "calibration_frames": 0})");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_TRUE(meta.hasValue()) << meta.error();
    EXPECT_EQ(meta->jpegQuality, 70);
    EXPECT_EQ(meta->colourLevel, 100);
    EXPECT_EQ(meta->scenarioJson, "{}");
}

TEST(ClipMeta, MalformedJsonNamesTheFile)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"), R"({"fps": 5, "width": 320,)");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(meta.hasValue());
    expectErrorMentions(meta.error(), {tmp.sub("meta.json"), "malformed JSON"});
}

TEST(ClipMeta, NumberOverflowIsAnErrorNotAnAbort)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"),
              R"({"fps": 5, "width": 320, "height": 240, "calibration_frames": 10,
                  "jpeg_quality": 70, "colour_level": 100, "scenario": {"seed": 1e999}})");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(meta.hasValue());
    expectErrorMentions(meta.error(), {tmp.sub("meta.json"), "malformed JSON"});
}

TEST(ClipMeta, DeepNestingIsRejectedBeforeAnyCopy)
{
    TempDir tmp;
    const int depth = 200000;
    std::string text = R"({"fps": 5, "width": 320, "height": 240, "calibration_frames": 10,
                           "jpeg_quality": 70, "colour_level": 100, "scenario": {}, "extra": )";
    text += std::string(depth, '[') + std::string(depth, ']') + "}";
    writeFile(tmp.sub("meta.json"), text);
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(meta.hasValue());
    expectErrorMentions(meta.error(), {tmp.sub("meta.json"), "nested deeper than 64"});
}

TEST(ClipMeta, ModestNestingInTheScenarioIsKept)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"),
              R"({"fps": 5, "width": 320, "height": 240, "calibration_frames": 10,
                  "jpeg_quality": 70, "colour_level": 100,
                  "scenario": {"obstacles": [{"pos": [1, [2, 3]]}]}})");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_TRUE(meta.hasValue()) << meta.error();
    EXPECT_NE(meta->scenarioJson.find("obstacles"), std::string::npos);
}

TEST(ClipMeta, MissingKeyIsNamed)
{
    TempDir tmp;
    writeFile(tmp.sub("meta.json"), R"({"fps": 5, "width": 320, "height": 240})");
    auto meta = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(meta.hasValue());
    expectErrorMentions(meta.error(), {tmp.sub("meta.json"), "calibration_frames", "missing"});
}

TEST(ClipMeta, OutOfRangeValuesNameKeyAndRange)
{
    TempDir tmp;
    const std::string base = R"("width": 320, "height": 240, "calibration_frames": 10)";
    const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
        {R"({"fps": 0, )" + base + "}", {"\"fps\"", "(0, 120]"}},
        {R"({"fps": 500, )" + base + "}", {"\"fps\"", "(0, 120]"}},
        {R"({"fps": "5", )" + base + "}", {"\"fps\"", "(0, 120]"}},
        {R"({"fps": 5, "jpeg_quality": 0, )" + base + "}", {"\"jpeg_quality\"", "[1, 100]"}},
        {R"({"fps": 5, "colour_level": 101, )" + base + "}", {"\"colour_level\"", "[0, 100]"}},
        {R"({"fps": 5, "width": 320.5, "height": 240, "calibration_frames": 10})", {"\"width\"", "integer"}},
        {R"({"fps": 5, "width": 320, "height": -1, "calibration_frames": 10})", {"\"height\"", "[8, 8192]"}},
        {R"({"fps": 5, "scenario": [1, 2], )" + base + "}", {"\"scenario\"", "object"}},
        {R"([1, 2, 3])", {"not a JSON object"}},
    };
    for (const auto& [text, parts] : cases) {
        writeFile(tmp.sub("meta.json"), text);
        auto meta = readMeta(tmp.sub("meta.json"));
        ASSERT_FALSE(meta.hasValue()) << text;
        expectErrorMentions(meta.error(), parts);
    }
}

TEST(ClipMeta, MissingAndOversizeFilesAreRejected)
{
    TempDir tmp;
    auto missing = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(missing.hasValue());
    expectErrorMentions(missing.error(), {tmp.sub("meta.json"), "not found"});
    writeFile(tmp.sub("meta.json"), std::string(kMaxMetaJsonBytes + 1, ' '));
    auto huge = readMeta(tmp.sub("meta.json"));
    ASSERT_FALSE(huge.hasValue());
    expectErrorMentions(huge.error(), {"bytes"});
}

TEST(ClipMeta, WriteRejectsInvalidValues)
{
    TempDir tmp;
    ClipMeta meta;
    meta.jpegQuality = 101;
    const Status status = writeMeta(meta, tmp.sub("meta.json"));
    ASSERT_FALSE(status.isOk());
    expectErrorMentions(status.message(), {"jpeg_quality", "[1, 100]"});
    EXPECT_FALSE(std::filesystem::exists(tmp.sub("meta.json")));
    meta = ClipMeta{};
    meta.scenarioJson = "not json";
    EXPECT_FALSE(writeMeta(meta, tmp.sub("meta.json")).isOk());
}

TEST(ClipMeta, ParseAndFormatInMemoryMatchTheFileFunctions)
{
    TempDir tmp;
    const std::string text =
        R"({"fps": 12.5, "width": 64, "height": 48, "calibration_frames": 3, "scenario": {"seed": 2}, "rig": [1, 2]})";
    writeFile(tmp.sub("meta.json"), text);
    auto fromFile = readMeta(tmp.sub("meta.json"));
    auto fromText = parseMeta(text, "in-memory meta");
    ASSERT_TRUE(fromFile.hasValue()) << fromFile.error();
    ASSERT_TRUE(fromText.hasValue()) << fromText.error();
    EXPECT_EQ(fromText->fps, fromFile->fps);
    EXPECT_EQ(fromText->width, fromFile->width);
    EXPECT_EQ(fromText->calibrationFrames, fromFile->calibrationFrames);
    EXPECT_EQ(fromText->scenarioJson, fromFile->scenarioJson);
    EXPECT_EQ(fromText->extraJson, R"({"rig":[1,2]})");

    auto formatted = formatMeta(*fromText, "in-memory meta");
    ASSERT_TRUE(formatted.hasValue()) << formatted.error();
    ASSERT_TRUE(writeMeta(*fromText, tmp.sub("rewritten.json")).isOk());
    EXPECT_EQ(*formatted, testing::readFile(tmp.sub("rewritten.json")));

    auto bad = parseMeta(R"({"fps": 5})", "in-memory meta");
    ASSERT_FALSE(bad.hasValue());
    expectErrorMentions(bad.error(), {"in-memory meta", "width"});
    auto huge = parseMeta(std::string(kMaxMetaJsonBytes + 1, ' '), "in-memory meta");
    ASSERT_FALSE(huge.hasValue());
    expectErrorMentions(huge.error(), {"in-memory meta", "more than the"});
    ClipMeta invalid;
    invalid.colourLevel = -1;
    auto rejected = formatMeta(invalid, "in-memory meta");
    ASSERT_FALSE(rejected.hasValue());
    expectErrorMentions(rejected.error(), {"in-memory meta", "colour_level"});
}

}  // namespace
}  // namespace activelight::media
