// ClipReader: clips from the ffmpeg command-line tool and damaged clips.
#include "media_test_util.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>

namespace activelight::media {
namespace {

using testing::TempDir;

constexpr const char* kMeta = R"({"fps": 5, "width": 320, "height": 240, "calibration_frames": 2})";

// Renders PNG frames and runs the real ffmpeg binary to make CLIP/video.avi.
void writeClipWithFfmpeg(const TempDir& tmp, const std::string& clip, int frames, const std::string& codecArgs)
{
    std::filesystem::create_directories(tmp.sub("png"));
    std::filesystem::create_directories(clip);
    for (int i = 0; i < frames; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%03d.png", i);
        ASSERT_TRUE(cv::imwrite((tmp.path() / "png" / name).string(), testing::syntheticFrame(i)));
    }
    const std::string command = "ffmpeg -nostdin -loglevel error -y -framerate 5 -i '" + tmp.sub("png") +
                                "/frame_%03d.png' " + codecArgs + " '" + clip + "/video.avi'";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    testing::writeFile(clip + "/meta.json", kMeta);
}

std::string labelsFor(int frames)
{
    std::string text = "frame,t_s,obstacle,kind,distance_m\n";
    for (int i = 0; i < frames; ++i) {
        char row[64];
        std::snprintf(row, sizeof row, "%d,%.3f,0,none,\n", i, i / 5.0);
        text += row;
    }
    return text;
}

// Reads every frame; returns the count, or the first error.
Expected<int> readAll(ClipReader& reader)
{
    cv::Mat frame;
    int frames = 0;
    while (true) {
        auto more = reader.next(frame);
        if (!more) {
            return more.status();
        }
        if (!*more) {
            return frames;
        }
        if (testing::frameIndexFromImage(frame) != frames) {
            return Status::error("frame " + std::to_string(frames) + " out of order");
        }
        ++frames;
    }
}

TEST(ClipReader, ReadsClipWrittenByTheFfmpegTool)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    writeClipWithFfmpeg(tmp, clip, 8, "-c:v mjpeg -q:v 3 -pix_fmt yuvj420p");
    testing::writeFile(clip + "/labels.csv", labelsFor(8));
    auto reader = ClipReader::open(clip);
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    auto frames = readAll(**reader);
    ASSERT_TRUE(frames.hasValue()) << frames.error();
    EXPECT_EQ(*frames, 8);
}

TEST(ClipReader, RejectsVideoThatIsNotMjpeg)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    writeClipWithFfmpeg(tmp, clip, 3, "-c:v mpeg4");
    auto reader = ClipReader::open(clip);
    ASSERT_FALSE(reader.hasValue());
    EXPECT_NE(reader.error().find(clip + "/video.avi"), std::string::npos) << reader.error();
    EXPECT_NE(reader.error().find("expected mjpeg"), std::string::npos) << reader.error();
}

TEST(ClipReader, TruncatedVideoGivesAnErrorNamingTheFile)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    testing::writeSyntheticClip(clip, 10);
    const std::string video = clip + "/video.avi";
    std::filesystem::resize_file(video, std::filesystem::file_size(video) * 6 / 10);
    auto reader = ClipReader::open(clip);
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    auto frames = readAll(**reader);
    ASSERT_FALSE(frames.hasValue());
    EXPECT_NE(frames.error().find(video), std::string::npos) << frames.error();
    EXPECT_NE(frames.error().find("truncated"), std::string::npos) << frames.error();
}

TEST(ClipReader, LabelRowCountMismatchIsReported)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    testing::writeSyntheticClip(clip, 6, false);
    testing::writeFile(clip + "/labels.csv", labelsFor(9));
    auto reader = ClipReader::open(clip);
    ASSERT_FALSE(reader.hasValue());
    EXPECT_NE(reader.error().find("labels.csv: has 9 rows"), std::string::npos) << reader.error();
    EXPECT_NE(reader.error().find("6 frames"), std::string::npos) << reader.error();

    testing::writeFile(clip + "/labels.csv", labelsFor(4));
    reader = ClipReader::open(clip);
    ASSERT_FALSE(reader.hasValue());
    EXPECT_NE(reader.error().find("has 4 rows"), std::string::npos) << reader.error();
}

TEST(ClipReader, MissingLabelsMeansLiveRecording)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    testing::writeSyntheticClip(clip, 4, false);
    auto reader = ClipReader::open(clip + "///");
    ASSERT_TRUE(reader.hasValue()) << reader.error();
    EXPECT_EQ((*reader)->labels(), nullptr);
    EXPECT_EQ((*reader)->dir(), clip);
    auto frames = readAll(**reader);
    ASSERT_TRUE(frames.hasValue()) << frames.error();
    EXPECT_EQ(*frames, 4);
}

TEST(ClipReader, MissingOrDamagedFilesAreNamed)
{
    TempDir tmp;
    const std::string clip = tmp.sub("clip");
    auto missingDir = ClipReader::open(clip);
    ASSERT_FALSE(missingDir.hasValue());
    EXPECT_NE(missingDir.error().find("clip folder not found"), std::string::npos) << missingDir.error();

    testing::writeSyntheticClip(clip, 3);
    testing::writeFile(clip + "/meta.json", R"({"fps": 5, "width": 320, "height")");
    auto badMeta = ClipReader::open(clip);
    ASSERT_FALSE(badMeta.hasValue());
    EXPECT_NE(badMeta.error().find(clip + "/meta.json: malformed JSON"), std::string::npos) << badMeta.error();

    testing::writeFile(clip + "/meta.json", R"({"fps": 5, "width": 640, "height": 480, "calibration_frames": 1})");
    auto wrongSize = ClipReader::open(clip);
    ASSERT_FALSE(wrongSize.hasValue());
    EXPECT_NE(wrongSize.error().find("video is 320x240 but meta.json says 640x480"), std::string::npos)
        << wrongSize.error();

    testing::writeFile(clip + "/meta.json", kMeta);
    testing::writeFile(clip + "/labels.csv", "frame,t_s\n");
    auto badLabels = ClipReader::open(clip);
    ASSERT_FALSE(badLabels.hasValue());
    EXPECT_NE(badLabels.error().find(clip + "/labels.csv: line 1"), std::string::npos) << badLabels.error();

    std::filesystem::remove(clip + "/labels.csv");
    testing::writeFile(clip + "/video.avi", "RIFF nonsense");
    auto badVideo = ClipReader::open(clip);
    ASSERT_FALSE(badVideo.hasValue());
    EXPECT_NE(badVideo.error().find(clip + "/video.avi"), std::string::npos) << badVideo.error();

    std::filesystem::remove(clip + "/video.avi");
    auto noVideo = ClipReader::open(clip);
    ASSERT_FALSE(noVideo.hasValue());
    EXPECT_NE(noVideo.error().find(clip + "/video.avi: file not found"), std::string::npos) << noVideo.error();
}

}  // namespace
}  // namespace activelight::media
