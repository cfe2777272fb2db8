// The capture of an Axis-style HTTP MJPEG camera (FFmpeg's http protocol and
// mpjpeg demuxer) against the in-test camera: Digest and Basic authentication
// with right and wrong credentials, backoff, and settings changed while
// streaming (the VAPIX URL is rebuilt and the stream reopened).
#include "activelight/agent/capture.h"

#include "activelight/media/clip.h"
#include "mjpeg_http_server.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

namespace activelight::agent {
namespace {

using namespace std::chrono_literals;
using testing::HttpAuth;
using testing::MjpegHttpServer;

constexpr int kBackoffMinMs = 100;
constexpr int kBackoffMaxMs = 400;

CameraConfig cameraConfig(const std::string& url)
{
    CameraConfig c;
    c.source = url;
    c.openTimeoutMs = 3000;
    c.readTimeoutMs = 2000;
    c.reconnectMinMs = kBackoffMinMs;
    c.reconnectMaxMs = kBackoffMaxMs;
    return c;
}

// Frames taken from the slot within `timeout`, at most `wanted`.
std::vector<CapturedFrame> takeFrames(LatestSlot<CapturedFrame>& slot, std::size_t wanted,
                                      std::chrono::milliseconds timeout)
{
    std::vector<CapturedFrame> frames;
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (frames.size() < wanted && std::chrono::steady_clock::now() < until) {
        if (auto f = slot.take(100ms)) {
            frames.push_back(std::move(*f));
        }
    }
    return frames;
}

struct Streaming {
    Streaming(const CameraConfig& config)
    {
        auto source = createFrameSource(config, nullptr);
        EXPECT_TRUE(source) << source.error();
        if (source) {
            capture = std::make_unique<CaptureThread>(config, std::move(*source), slot);
            capture->start();
        }
    }
    LatestSlot<CapturedFrame> slot;
    std::unique_ptr<CaptureThread> capture;
};

int countWithAuthorization(const std::vector<testing::ServedRequest>& requests, const std::string& scheme)
{
    return static_cast<int>(std::count_if(requests.begin(), requests.end(), [&](const auto& r) {
        return r.authorization.rfind(scheme, 0) == 0;
    }));
}

void expectFramesWithCredentials(HttpAuth auth, const std::string& scheme)
{
    MjpegHttpServer camera(auth, "operator", "s3cret:pass");
    ASSERT_TRUE(camera.start());
    Streaming s(cameraConfig(camera.url("operator", "s3cret:pass")));
    ASSERT_TRUE(s.capture);
    const auto frames = takeFrames(s.slot, 5, 15s);
    s.capture->stop();
    ASSERT_EQ(frames.size(), 5U) << s.capture->lastError();
    for (const auto& f : frames) {
        EXPECT_EQ(f.width, 320);
        EXPECT_EQ(f.height, 240);
        EXPECT_TRUE(media::jpegComplete(f.jpeg));  // the part body, boundaries stripped
    }
    const auto requests = camera.requests();
    EXPECT_GE(countWithAuthorization(requests, scheme), 1);
    // The password never travels in clear to a camera that asks for Digest.
    if (auth == HttpAuth::Digest) {
        EXPECT_EQ(countWithAuthorization(requests, "Basic "), 0);
    }
    EXPECT_TRUE(std::any_of(requests.begin(), requests.end(), [](const auto& r) { return r.status == 200; }));
    EXPECT_EQ(s.capture->stats().reconnects.load(), 0U);
}

void expectClearErrorAndBackoff(HttpAuth auth)
{
    MjpegHttpServer camera(auth, "operator", "right");
    ASSERT_TRUE(camera.start());
    Streaming s(cameraConfig(camera.url("operator", "wrong-password")));
    ASSERT_TRUE(s.capture);
    std::this_thread::sleep_for(2000ms);
    const std::string error = s.capture->lastError();
    const std::uint32_t opens = s.capture->stats().openAttempts.load();
    s.capture->stop();
    camera.stop();

    EXPECT_FALSE(s.slot.take(0ms).has_value()) << "no frame without the right credentials";
    EXPECT_EQ(s.capture->stats().framesReceived.load(), 0U);
    EXPECT_NE(error.find("401"), std::string::npos) << error;
    EXPECT_NE(error.find("check user and password"), std::string::npos) << error;
    EXPECT_EQ(error.find("wrong-password"), std::string::npos) << "credentials leak into: " << error;
    const auto requests = camera.requests();
    for (const auto& r : requests) {
        EXPECT_EQ(r.status, 401) << r.target;
    }
    // Backoff 100, 200, 400, 400 ms... allows at most 7 opens in 2 s; a
    // spinning loop would make hundreds. Each open is one unauthenticated
    // request and at most a few answers to the challenge.
    EXPECT_GE(opens, 2U) << "the capture keeps retrying";
    EXPECT_LE(opens, 8U);
    EXPECT_LE(requests.size(), 4U * opens);
    std::vector<std::chrono::steady_clock::time_point> firstOfOpen;
    for (const auto& r : requests) {
        if (r.authorization.empty()) {
            firstOfOpen.push_back(r.at);
        }
    }
    ASSERT_GE(firstOfOpen.size(), 2U);
    // The waits double from the minimum up to the cap (sleeps are never shorter).
    for (std::size_t i = 1; i < firstOfOpen.size(); ++i) {
        const int backoffMs = i > 8 ? kBackoffMaxMs : std::min(kBackoffMinMs << (i - 1), kBackoffMaxMs);
        EXPECT_GE(firstOfOpen[i] - firstOfOpen[i - 1], std::chrono::milliseconds(backoffMs - 5)) << "open " << i;
    }
}

TEST(CaptureHttp, DigestCredentialsGetFrames) { expectFramesWithCredentials(HttpAuth::Digest, "Digest "); }

TEST(CaptureHttp, BasicCredentialsGetFrames) { expectFramesWithCredentials(HttpAuth::Basic, "Basic "); }

TEST(CaptureHttp, WrongDigestCredentialsFailClearlyAndBackOff) { expectClearErrorAndBackoff(HttpAuth::Digest); }

TEST(CaptureHttp, WrongBasicCredentialsFailClearlyAndBackOff) { expectClearErrorAndBackoff(HttpAuth::Basic); }

TEST(CaptureHttp, MissingCredentialsAreAClearError)
{
    MjpegHttpServer camera(HttpAuth::Digest, "operator", "right");
    ASSERT_TRUE(camera.start());
    Streaming s(cameraConfig(camera.url("", "")));
    ASSERT_TRUE(s.capture);
    std::this_thread::sleep_for(600ms);
    s.capture->stop();
    EXPECT_NE(s.capture->lastError().find("check user and password"), std::string::npos) << s.capture->lastError();
}

TEST(CaptureHttp, SettingsRebuildTheVapixUrlAndReconnect)
{
    MjpegHttpServer camera(HttpAuth::Digest, "operator", "pw");
    ASSERT_TRUE(camera.start());
    Streaming s(cameraConfig(camera.url("operator", "pw")));
    ASSERT_TRUE(s.capture);
    ASSERT_TRUE(s.capture->supportsSettings());
    auto before = takeFrames(s.slot, 2, 15s);
    ASSERT_EQ(before.size(), 2U) << s.capture->lastError();
    EXPECT_EQ(before.back().width, 320);

    ASSERT_TRUE(s.capture->applySettings({640, 480, 10.0, 50, 40}));
    std::vector<CapturedFrame> after;
    const auto until = std::chrono::steady_clock::now() + 15s;
    while (std::chrono::steady_clock::now() < until && (after.empty() || after.back().width != 640)) {
        if (auto f = s.slot.take(100ms)) {
            after.push_back(std::move(*f));
        }
    }
    s.capture->stop();
    ASSERT_FALSE(after.empty());
    EXPECT_EQ(after.back().width, 640);
    EXPECT_EQ(after.back().height, 480);
    EXPECT_EQ(s.capture->stats().reconnects.load(), 1U);
    EXPECT_TRUE(s.capture->lastError().empty()) << "a settings change is not an error: " << s.capture->lastError();
    const auto requests = camera.requests();
    ASSERT_FALSE(requests.empty());
    EXPECT_EQ(requests.front().target,
              "/axis-cgi/mjpg/video.cgi?resolution=320x240&fps=5&compression=30&color=1&colorlevel=100");
    EXPECT_EQ(requests.back().status, 200);
    EXPECT_EQ(requests.back().target,
              "/axis-cgi/mjpg/video.cgi?resolution=640x480&fps=10&compression=50&color=1&colorlevel=40");
}

}  // namespace
}  // namespace activelight::agent
