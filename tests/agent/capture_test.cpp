// Tests of the capture helpers and the capture thread on a real clip folder.
#include "activelight/agent/capture.h"

#include "activelight/media/clip.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace activelight::agent {
namespace {

using namespace std::chrono_literals;

TEST(Capture, RedactsCredentials)
{
    EXPECT_EQ(redactCredentials("http://root:secret@10.0.0.9/axis-cgi/mjpg/video.cgi"),
              "http://***@10.0.0.9/axis-cgi/mjpg/video.cgi");
    EXPECT_EQ(redactCredentials("http://10.0.0.9/a@b"), "http://10.0.0.9/a@b");
    EXPECT_EQ(redactCredentials("clips/x"), "clips/x");
}

TEST(Capture, VapixQueryFollowsTheSettings)
{
    const CameraSettings s{640, 480, 30.0, 20, 50};
    EXPECT_EQ(withVapixQuery("http://cam/axis-cgi/mjpg/video.cgi?resolution=320x240", s),
              "http://cam/axis-cgi/mjpg/video.cgi?resolution=640x480&fps=30&compression=20&color=1&colorlevel=50");
    EXPECT_EQ(withVapixQuery("http://cam/stream.mjpg", s), "http://cam/stream.mjpg");
}

TEST(Capture, UnknownSourcesAreErrors)
{
    CameraConfig c;
    c.source = "/nonexistent/file.avi";
    EXPECT_FALSE(createFrameSource(c, nullptr));
    c.source = "rtsp://cam/stream";
    EXPECT_FALSE(createFrameSource(c, nullptr));
}

TEST(Capture, SimSourceAcceptsOnlyTheScriptedMotionOption)
{
    CameraConfig c;
    c.source = "sim://demo?speed=9";
    auto bad = createFrameSource(c, nullptr);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("?motion=scripted"), std::string::npos) << bad.error();
    c.source = "sim://demo?motion=scripted";
    EXPECT_TRUE(createFrameSource(c, nullptr)) << "a scripted sim source is valid";
}

TEST(Capture, ClipFramesReachTheSlotStampedAndInOrder)
{
    const std::string dir = std::filesystem::temp_directory_path() / ("capture-test-" + std::to_string(::getpid()));
    media::ClipMeta meta;
    meta.fps = 50;
    auto writer = media::ClipWriter::create(dir, meta);
    ASSERT_TRUE(writer) << writer.error();
    for (int i = 0; i < 10; ++i) {
        cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(i * 20, 0, 0));
        ASSERT_TRUE((*writer)->write(frame));
    }
    ASSERT_TRUE((*writer)->close());

    CameraConfig config;
    config.source = dir;
    config.loop = false;
    config.asFastAsPossible = true;
    auto source = createFrameSource(config, nullptr);
    ASSERT_TRUE(source) << source.error();
    LatestSlot<CapturedFrame> slot;
    CaptureThread capture(config, std::move(*source), slot);
    capture.start();
    std::vector<CapturedFrame> frames;
    while (frames.size() < 10) {
        auto f = slot.take(10s);
        ASSERT_TRUE(f.has_value()) << "only " << frames.size() << " frames arrived";
        frames.push_back(std::move(*f));
    }
    capture.stop();
    for (std::size_t i = 0; i < frames.size(); ++i) {
        EXPECT_EQ(frames[i].index, i);
        EXPECT_FALSE(frames[i].jpeg.empty());
        EXPECT_EQ(frames[i].width, 320);
        EXPECT_GT(frames[i].captureUs, 0);
        if (i > 0) {
            EXPECT_GE(frames[i].arrivalSteadyUs, frames[i - 1].arrivalSteadyUs);
        }
    }
    EXPECT_EQ(slot.dropped(), 0U);  // as fast as possible waits for the consumer
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace activelight::agent
