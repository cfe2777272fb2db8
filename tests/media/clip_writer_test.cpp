// ClipWriter: round trips, packet passthrough, input checks, crash safety.
#include "media_test_util.h"

#include <gtest/gtest.h>

#include <csignal>
#include <sys/wait.h>
#include <unistd.h>

namespace activelight::media {
namespace {

using testing::TempDir;

TEST(ClipWriter, RoundTripFramesLabelsAndMeta)
{
    TempDir tmp;
    ClipMeta meta;
    meta.calibrationFrames = 3;
    meta.scenarioJson = R"({"obstacle":"box"})";
    testing::writeSyntheticClip(tmp.sub("clip"), 12, true, meta);
    ASSERT_TRUE(isClipDir(tmp.sub("clip")));
    auto reader = ClipReader::open(tmp.sub("clip"));
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    EXPECT_EQ((*reader)->meta().calibrationFrames, 3);
    EXPECT_EQ((*reader)->meta().scenarioJson, R"({"obstacle":"box"})");
    ASSERT_NE((*reader)->labels(), nullptr);
    EXPECT_EQ((*reader)->labels()->size(), 12U);
    cv::Mat frame;
    for (int i = 0; i < 12; ++i) {
        EXPECT_EQ((*reader)->position(), i);
        auto more = (*reader)->next(frame);
        ASSERT_TRUE(more.hasValue()) << more.error();
        ASSERT_TRUE(*more);
        EXPECT_EQ(frame.size(), cv::Size(320, 240));
        EXPECT_EQ(testing::frameIndexFromImage(frame), i);
    }
    auto end = (*reader)->next(frame);
    ASSERT_TRUE(end.hasValue()) << end.error();
    EXPECT_FALSE(*end);
    EXPECT_FALSE(*(*reader)->next(frame));
}

TEST(ClipWriter, PassesJpegPacketsThroughUnchanged)
{
    TempDir tmp;
    ClipMeta meta;
    meta.fps = 12.5;
    meta.width = 160;
    meta.height = 120;
    std::vector<std::string> jpegs;
    {
        auto writer = ClipWriter::create(tmp.sub("clip"), meta);
        ASSERT_TRUE(writer.hasValue()) << writer.error();
        for (int i = 0; i < 5; ++i) {
            auto jpeg = encodeJpeg(testing::syntheticFrame(i, 160, 120), 40 + 10 * i);
            ASSERT_TRUE(jpeg.hasValue());
            jpegs.push_back(*jpeg);
            ASSERT_TRUE((*writer)->writeJpeg(*jpeg).isOk());
        }
        EXPECT_EQ((*writer)->framesWritten(), 5);
        ASSERT_TRUE((*writer)->close().isOk());
    }
    EXPECT_FALSE(std::filesystem::exists(tmp.sub("clip/labels.csv")));
    auto reader = ClipReader::open(tmp.sub("clip"));
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    EXPECT_EQ((*reader)->labels(), nullptr);
    EXPECT_DOUBLE_EQ((*reader)->meta().fps, 12.5);
    std::string jpeg;
    for (const auto& expected : jpegs) {
        auto more = (*reader)->nextJpeg(jpeg);
        ASSERT_TRUE(more.hasValue() && *more) << more.error();
        EXPECT_EQ(jpeg, expected);
    }
    EXPECT_FALSE(*(*reader)->nextJpeg(jpeg));
}

TEST(ClipWriter, RejectsFramesOfTheWrongSizeOrKind)
{
    TempDir tmp;
    auto writer = ClipWriter::create(tmp.sub("clip"), ClipMeta{});
    ASSERT_TRUE(writer.hasValue()) << writer.error();
    auto big = encodeJpeg(testing::syntheticFrame(0, 640, 480), 70);
    ASSERT_TRUE(big.hasValue());
    const Status wrongSize = (*writer)->writeJpeg(*big);
    ASSERT_FALSE(wrongSize.isOk());
    EXPECT_NE(wrongSize.message().find("640x480"), std::string::npos) << wrongSize.message();
    EXPECT_FALSE((*writer)->writeJpeg("not a jpeg").isOk());
    auto good = encodeJpeg(testing::syntheticFrame(0), 70);
    ASSERT_TRUE(good.hasValue());
    EXPECT_FALSE((*writer)->writeJpeg(good->substr(0, good->size() - 10)).isOk());
    EXPECT_FALSE((*writer)->write(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))).isOk());
    EXPECT_EQ((*writer)->framesWritten(), 0);
    EXPECT_TRUE((*writer)->writeJpeg(*good).isOk());
    EXPECT_TRUE((*writer)->close().isOk());
    EXPECT_FALSE((*writer)->writeJpeg(*good).isOk());
}

TEST(ClipWriter, CloseReportsLabelCountMismatch)
{
    TempDir tmp;
    auto writer = ClipWriter::create(tmp.sub("clip"), ClipMeta{});
    ASSERT_TRUE(writer.hasValue());
    ASSERT_TRUE((*writer)->write(testing::syntheticFrame(0)).isOk());
    ASSERT_TRUE((*writer)->write(testing::syntheticFrame(1)).isOk());
    (*writer)->addLabel(testing::labelFor(0, 5.0, false));
    const Status status = (*writer)->close();
    ASSERT_FALSE(status.isOk());
    EXPECT_NE(status.message().find("labels.csv"), std::string::npos) << status.message();
}

TEST(ClipWriter, CreateRejectsInvalidMeta)
{
    TempDir tmp;
    ClipMeta meta;
    meta.fps = 0;
    auto writer = ClipWriter::create(tmp.sub("clip"), meta);
    ASSERT_FALSE(writer.hasValue());
    EXPECT_NE(writer.error().find("fps"), std::string::npos) << writer.error();
}

TEST(ClipWriter, ClipKilledMidWriteIsReadableUpToItsLastFrame)
{
    TempDir tmp;
    const std::string dir = tmp.sub("clip");
    // Encoded before fork so the child only touches the muxer.
    std::vector<std::string> jpegs;
    for (int i = 0; i < 12; ++i) {
        jpegs.push_back(*encodeJpeg(testing::syntheticFrame(i), 70));
    }
    int ready[2];
    ASSERT_EQ(pipe(ready), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        close(ready[0]);
        auto writer = ClipWriter::create(dir, ClipMeta{});
        bool ok = writer.hasValue();
        for (const auto& jpeg : jpegs) {
            ok = ok && (*writer)->writeJpeg(jpeg).isOk();
        }
        const char state = ok ? 'y' : 'n';
        (void)!write(ready[1], &state, 1);
        pause();  // killed here, the writer still open
        _exit(0);
    }
    close(ready[1]);
    char state = 0;
    ASSERT_EQ(read(ready[0], &state, 1), 1);
    close(ready[0]);
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_EQ(state, 'y');
    ASSERT_TRUE(WIFSIGNALED(status));

    auto reader = ClipReader::open(dir);
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    cv::Mat frame;
    int frames = 0;
    while (true) {
        auto more = (*reader)->next(frame);
        ASSERT_TRUE(more.hasValue()) << more.error();
        if (!*more) {
            break;
        }
        EXPECT_EQ(testing::frameIndexFromImage(frame), frames);
        ++frames;
    }
    EXPECT_EQ(frames, 12);
}

}  // namespace
}  // namespace activelight::media
