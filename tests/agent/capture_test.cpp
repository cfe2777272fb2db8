// Tests of the capture helpers and the capture thread on a real clip folder.
#include "activelight/agent/capture.h"

#include "activelight/media/clip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <thread>
#include <unistd.h>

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

TEST(Capture, HttpInputUsesTheMjpegDemuxerAndLeavesTheAuthSchemeToTheCamera)
{
    CameraConfig c;
    c.source = "http://user:pw@cam/axis-cgi/mjpg/video.cgi";
    c.readTimeoutMs = 1500;
    const FfmpegInput in = ffmpegInput(c, CameraSettings{});
    EXPECT_EQ(in.format, "mpjpeg");
    const auto has = [&](const std::string& key, const std::string& value) {
        return std::find(in.options.begin(), in.options.end(), std::pair{key, value}) != in.options.end();
    };
    EXPECT_TRUE(has("rw_timeout", "1500000"));
    EXPECT_TRUE(has("fflags", "nobuffer"));
    EXPECT_TRUE(std::none_of(in.options.begin(), in.options.end(), [](const auto& o) { return o.first == "auth_type"; }))
        << "a forced scheme would send Basic credentials to a Digest camera and fail";
}

TEST(CaptureV4l2, OptionsAskForMjpegAtTheConfiguredSizeAndRate)
{
    CameraConfig c;
    c.source = "/dev/video0";
    FfmpegInput in = ffmpegInput(c, CameraSettings{640, 480, 15.0, 30, 100});
    EXPECT_EQ(in.format, "video4linux2");
    const auto value = [&](const std::string& key) {
        const auto it = std::find_if(in.options.begin(), in.options.end(), [&](const auto& o) { return o.first == key; });
        return it == in.options.end() ? std::string("(absent)") : it->second;
    };
    EXPECT_EQ(value("video_size"), "640x480");
    EXPECT_EQ(value("framerate"), "15");
    EXPECT_EQ(value("input_format"), "mjpeg");
    in = ffmpegInput(c, CameraSettings{320, 240, 7.5, 30, 100});
    EXPECT_EQ(value("video_size"), "320x240");
    EXPECT_EQ(value("framerate"), "7.500");
    c.source = "clips/run.avi";
    EXPECT_TRUE(ffmpegInput(c, CameraSettings{}).format.empty()) << "files are probed";
}

TEST(CaptureV4l2, MissingDeviceIsAClearErrorAndBacksOff)
{
    CameraConfig config;
    config.source = "/dev/video97";
    ASSERT_FALSE(std::filesystem::exists(config.source));
    config.reconnectMinMs = 100;
    config.reconnectMaxMs = 400;
    auto source = createFrameSource(config, nullptr);
    ASSERT_TRUE(source) << "a camera plugged in later must be picked up: " << source.error();
    EXPECT_TRUE((*source)->supportsSettings());
    LatestSlot<CapturedFrame> slot;
    CaptureThread capture(config, std::move(*source), slot);
    capture.start();
    std::this_thread::sleep_for(1500ms);
    const std::string error = capture.lastError();
    const std::uint32_t opens = capture.stats().openAttempts.load();
    capture.stop();
    EXPECT_NE(error.find("/dev/video97"), std::string::npos) << error;
    EXPECT_NE(error.find("No such file or directory"), std::string::npos) << error;
    EXPECT_FALSE(capture.stats().connected.load());
    // 100, 200, 400, 400 ms: at most 6 opens in 1.5 s, not a busy loop.
    EXPECT_GE(opens, 2U);
    EXPECT_LE(opens, 6U);
}

TEST(CaptureSim, SettingsChangeTheRenderedCameraWhileStreaming)
{
    CameraConfig config;
    config.source = "sim://demo";
    config.reconnectMinMs = 50;
    auto source = createFrameSource(config, nullptr);
    ASSERT_TRUE(source) << source.error();
    ASSERT_TRUE((*source)->supportsSettings());
    LatestSlot<CapturedFrame> slot;
    CaptureThread capture(config, std::move(*source), slot);
    capture.start();
    auto first = slot.take(20s);
    ASSERT_TRUE(first.has_value()) << capture.lastError();
    EXPECT_EQ(first->width, 320);
    EXPECT_TRUE(first->truthKnown);

    ASSERT_TRUE(capture.applySettings({640, 480, 10.0, 60, 20}));
    std::optional<CapturedFrame> after;
    const auto until = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < until && !(after && after->width == 640)) {
        after = slot.take(200ms);
    }
    capture.stop();
    ASSERT_TRUE(after.has_value());
    EXPECT_EQ(after->width, 640);
    EXPECT_EQ(after->height, 480);
    auto jpegSize = media::jpegSize(after->jpeg);
    ASSERT_TRUE(jpegSize) << jpegSize.error();
    EXPECT_EQ(*jpegSize, cv::Size(640, 480)) << "the live JPEG follows the new resolution";
    ASSERT_TRUE(after->rig);
    EXPECT_EQ(after->rig->width, 640) << "the rig calibration follows the camera";
}

TEST(CaptureSim, UnsupportedSettingsAreReported)
{
    CameraConfig config;
    config.source = "sim://demo";
    config.reconnectMinMs = 50;
    auto source = createFrameSource(config, nullptr);
    ASSERT_TRUE(source) << source.error();
    LatestSlot<CapturedFrame> slot;
    CaptureThread capture(config, std::move(*source), slot);
    capture.start();
    ASSERT_TRUE(slot.take(20s).has_value()) << capture.lastError();
    ASSERT_TRUE(capture.applySettings({800, 600, 5.0, 30, 100}));
    std::optional<CapturedFrame> later;
    for (int i = 0; i < 3; ++i) {
        later = slot.take(20s);
    }
    capture.stop();
    ASSERT_TRUE(later.has_value()) << "the camera keeps streaming";
    EXPECT_EQ(later->width, 320);
    EXPECT_NE(capture.lastError().find("800x600"), std::string::npos) << capture.lastError();
}

TEST(Capture, RecordedClipsRefuseSettings)
{
    const std::string dir = std::filesystem::temp_directory_path() / ("capture-settings-" + std::to_string(::getpid()));
    media::ClipMeta meta;
    auto writer = media::ClipWriter::create(dir, meta);
    ASSERT_TRUE(writer) << writer.error();
    ASSERT_TRUE((*writer)->write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(1, 2, 3))));
    ASSERT_TRUE((*writer)->close());
    CameraConfig config;
    config.source = dir;
    auto source = createFrameSource(config, nullptr);
    ASSERT_TRUE(source) << source.error();
    EXPECT_FALSE((*source)->supportsSettings());
    EXPECT_FALSE((*source)->applySettings({640, 480, 5.0, 30, 100}));
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace activelight::agent
