// labels.csv: exact output, strict reading, errors naming file and line.
#include "media_test_util.h"

#include <gtest/gtest.h>

namespace activelight::media {
namespace {

using testing::TempDir;
using testing::writeFile;

const std::string kHeader = "frame,t_s,obstacle,kind,distance_m\n";

TEST(Labels, WritesTheExactFormat)
{
    TempDir tmp;
    std::vector<LabelRow> rows = {testing::labelFor(0, 5.0, false), testing::labelFor(1, 5.0, false)};
    LabelRow negative;
    negative.frame = 2;
    negative.tS = 0.4;
    negative.obstacle = true;
    negative.kind = "negative";
    negative.distanceM = 2.345;
    rows.push_back(negative);
    ASSERT_TRUE(writeLabels(rows, tmp.sub("labels.csv")).isOk());
    EXPECT_EQ(testing::readFile(tmp.sub("labels.csv")),
              kHeader + "0,0.000,0,none,\n1,0.200,0,none,\n2,0.400,1,negative,2.35\n");
}

TEST(Labels, RoundTrips)
{
    TempDir tmp;
    std::vector<LabelRow> rows;
    for (int i = 0; i < 50; ++i) {
        rows.push_back(testing::labelFor(i, 10.0, i % 3 == 0));
    }
    ASSERT_TRUE(writeLabels(rows, tmp.sub("labels.csv")).isOk());
    auto read = readLabels(tmp.sub("labels.csv"));
    ASSERT_TRUE(read.hasValue()) << read.error();
    ASSERT_EQ(read->size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
        EXPECT_EQ((*read)[i].frame, rows[i].frame);
        EXPECT_NEAR((*read)[i].tS, rows[i].tS, 5e-4);
        EXPECT_EQ((*read)[i].obstacle, rows[i].obstacle);
        EXPECT_EQ((*read)[i].kind, rows[i].kind);
        EXPECT_EQ((*read)[i].distanceM.has_value(), rows[i].distanceM.has_value());
    }
}

TEST(Labels, AcceptsCrLfAndMissingFinalNewline)
{
    TempDir tmp;
    writeFile(tmp.sub("labels.csv"), "frame,t_s,obstacle,kind,distance_m\r\n0,0.000,0,none,\r\n1,0.200,1,positive,");
    auto read = readLabels(tmp.sub("labels.csv"));
    ASSERT_TRUE(read.hasValue()) << read.error();
    ASSERT_EQ(read->size(), 2U);
    EXPECT_TRUE((*read)[1].obstacle);
    EXPECT_FALSE((*read)[1].distanceM.has_value());
}

TEST(Labels, ErrorsNameFileLineAndProblem)
{
    TempDir tmp;
    const std::string path = tmp.sub("labels.csv");
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"frame,t,obstacle,kind,distance_m\n", "line 1: header"},
        {kHeader + "0,0.000,0,none\n", "line 2: expected 5"},
        {kHeader + "1,0.000,0,none,\n", "line 2: frame is '1', expected 0"},
        {kHeader + "0,0.000,0,none,\n0,0.200,0,none,\n", "line 3: frame is '0', expected 1"},
        {kHeader + "0,0.500,0,none,\n1,0.200,0,none,\n", "line 3: t_s"},
        {kHeader + "0,abc,0,none,\n", "line 2: t_s"},
        {kHeader + "0,0.000,2,none,\n", "line 2: obstacle is '2'"},
        {kHeader + "0,0.000,1,none,\n", "line 2: kind is 'none'"},
        {kHeader + "0,0.000,0,positive,\n", "line 2: kind is 'positive'"},
        {kHeader + "0,0.000,0,none,2.5\n", "line 2: distance_m is '2.5', expected empty"},
        {kHeader + "0,0.000,1,positive,-1\n", "line 2: distance_m"},
        {kHeader + "0,0.000,0,none,\n\n1,0.200,0,none,\n", "line 3: empty line"},
        {kHeader + "0,0.000,0,none," + std::string(300, ' ') + "\n", "line 2: line is longer"},
        {"", "file is empty"},
    };
    for (const auto& [text, expected] : cases) {
        writeFile(path, text);
        auto read = readLabels(path);
        ASSERT_FALSE(read.hasValue()) << text;
        EXPECT_NE(read.error().find(path), std::string::npos) << read.error();
        EXPECT_NE(read.error().find(expected), std::string::npos) << "wanted '" << expected << "' in " << read.error();
    }
}

TEST(Labels, MissingFileIsNamed)
{
    TempDir tmp;
    auto read = readLabels(tmp.sub("labels.csv"));
    ASSERT_FALSE(read.hasValue());
    EXPECT_NE(read.error().find(tmp.sub("labels.csv") + ": file not found"), std::string::npos) << read.error();
}

TEST(Labels, OversizeFileIsRejectedBeforeReading)
{
    TempDir tmp;
    writeFile(tmp.sub("labels.csv"), kHeader);
    std::filesystem::resize_file(tmp.sub("labels.csv"), kMaxLabelsCsvBytes + 1);
    auto read = readLabels(tmp.sub("labels.csv"));
    ASSERT_FALSE(read.hasValue());
    EXPECT_NE(read.error().find("more than the"), std::string::npos) << read.error();
}

TEST(Labels, WriteRejectsInconsistentRows)
{
    TempDir tmp;
    LabelRow row = testing::labelFor(0, 5.0, false);
    row.kind = "positive";
    EXPECT_FALSE(writeLabels({row}, tmp.sub("labels.csv")).isOk());
    row = testing::labelFor(1, 5.0, false);
    EXPECT_FALSE(writeLabels({row}, tmp.sub("labels.csv")).isOk());
    row = testing::labelFor(0, 5.0, false);
    row.distanceM = 1.0;
    EXPECT_FALSE(writeLabels({row}, tmp.sub("labels.csv")).isOk());
    row = testing::labelFor(0, 5.0, false);
    row.tS = 1e300;
    EXPECT_FALSE(writeLabels({row}, tmp.sub("labels.csv")).isOk());
}

TEST(Labels, ParseAndFormatInMemoryMatchTheFileFunctions)
{
    TempDir tmp;
    const std::string text = kHeader + "0,0.000,0,none,\n1,0.250,1,positive,1.50\n";
    writeFile(tmp.sub("labels.csv"), text);
    auto fromFile = readLabels(tmp.sub("labels.csv"));
    auto fromText = parseLabels(text, "in-memory labels");
    ASSERT_TRUE(fromFile.hasValue()) << fromFile.error();
    ASSERT_TRUE(fromText.hasValue()) << fromText.error();
    ASSERT_EQ(fromText->size(), 2U);
    EXPECT_EQ(fromText->size(), fromFile->size());
    EXPECT_EQ((*fromText)[1].kind, "positive");
    EXPECT_EQ((*fromText)[1].distanceM, (*fromFile)[1].distanceM);

    auto formatted = formatLabels(*fromText, "in-memory labels");
    ASSERT_TRUE(formatted.hasValue()) << formatted.error();
    EXPECT_EQ(*formatted, text);

    auto bad = parseLabels(kHeader + "0,0.000,1,none,\n", "in-memory labels");
    ASSERT_FALSE(bad.hasValue());
    EXPECT_NE(bad.error().find("in-memory labels: line 2: "), std::string::npos) << bad.error();
    std::string huge = kHeader;
    huge.resize(kMaxLabelsCsvBytes + 1, '\n');
    auto tooLong = parseLabels(huge, "in-memory labels");
    ASSERT_FALSE(tooLong.hasValue());
    EXPECT_NE(tooLong.error().find("more than the"), std::string::npos) << tooLong.error();
    LabelRow row = testing::labelFor(0, 5.0, false);
    row.frame = 3;
    EXPECT_FALSE(formatLabels({row}, "in-memory labels").hasValue());
}

}  // namespace
}  // namespace activelight::media
