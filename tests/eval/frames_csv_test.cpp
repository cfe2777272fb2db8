// The per-frame CSV contract: exact bytes, names, per-method file names.
#include "activelight/eval/frames_csv.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <unistd.h>

namespace activelight::eval {
namespace {

FrameOutcome outcome(bool obstacle, const std::string& kind, double ms)
{
    FrameOutcome frame;
    frame.obstacle = obstacle;
    frame.kind = kind;
    frame.ms = ms;
    return frame;
}

TEST(FramesCsv, ExactHeaderAndRows)
{
    const std::vector<FrameOutcome> a = {outcome(false, "none", 0.1234), outcome(true, "positive", 1.5),
                                         outcome(true, "negative", 12.0)};
    const std::vector<FrameOutcome> b = {outcome(false, "none", 0.0)};
    EXPECT_EQ(formatFramesCsv({{"box_front", &a}, {"clear", &b}}),
              "clip,frame,obstacle,kind,ms\n"
              "box_front,0,0,none,0.123\n"
              "box_front,1,1,positive,1.500\n"
              "box_front,2,1,negative,12.000\n"
              "clear,0,0,none,0.000\n");
}

TEST(FramesCsv, ClearFramesAlwaysSayNone)
{
    const std::vector<FrameOutcome> a = {outcome(false, "positive", 1.0), outcome(true, "bogus", 1.0)};
    EXPECT_EQ(formatFramesCsv({{"c", &a}}), "clip,frame,obstacle,kind,ms\nc,0,0,none,1.000\nc,1,1,none,1.000\n");
}

TEST(FramesCsv, HeaderOnlyForNoClips)
{
    EXPECT_EQ(formatFramesCsv({}), "clip,frame,obstacle,kind,ms\n");
}

TEST(FramesCsv, QuotesNamesThatNeedIt)
{
    const std::vector<FrameOutcome> a = {outcome(false, "none", 1.0)};
    EXPECT_EQ(formatFramesCsv({{"a,\"b\"", &a}}), "clip,frame,obstacle,kind,ms\n\"a,\"\"b\"\"\",0,0,none,1.000\n");
}

TEST(FramesCsv, ClipNameIsTheBaseNameWithoutTrailingSlashes)
{
    EXPECT_EQ(clipName("runs/box_front"), "box_front");
    EXPECT_EQ(clipName("runs/box_front/"), "box_front");
    EXPECT_EQ(clipName("runs/box_front///"), "box_front");
    EXPECT_EQ(clipName("/abs/path/clip1"), "clip1");
    EXPECT_EQ(clipName("clip2"), "clip2");
    EXPECT_EQ(clipName("clip2/"), "clip2");
}

TEST(FramesCsv, PerMethodPathInsertsTheNameBeforeTheExtension)
{
    EXPECT_EQ(perMethodPath("out.csv", "camshift"), "out_camshift.csv");
    EXPECT_EQ(perMethodPath("res/out.csv", "flow"), "res/out_flow.csv");
    EXPECT_EQ(perMethodPath("res/out", "flow"), "res/out_flow");
    EXPECT_EQ(perMethodPath("a.b/out", "template"), "a.b/out_template");
    EXPECT_EQ(perMethodPath("a.b/out.tar.csv", "boundary"), "a.b/out.tar_boundary.csv");
    EXPECT_EQ(perMethodPath("dir/.csv", "lattice"), "dir/.csv_lattice");
}

TEST(FramesCsv, WriteCreatesTheFileAndReportsBadPaths)
{
    const auto dir = std::filesystem::temp_directory_path() / ("activelight-csv-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::vector<FrameOutcome> a = {outcome(true, "positive", 2.0)};
    const std::string path = (dir / "frames.csv").string();
    ASSERT_TRUE(writeFramesCsv(path, {{"c", &a}}).isOk());
    std::ifstream in(path);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_EQ(text, "clip,frame,obstacle,kind,ms\nc,0,1,positive,2.000\n");
    const Status bad = writeFramesCsv((dir / "missing" / "frames.csv").string(), {});
    EXPECT_FALSE(bad.isOk());
    EXPECT_NE(bad.message().find("missing/frames.csv"), std::string::npos) << bad.message();
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace activelight::eval
