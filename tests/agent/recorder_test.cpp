// Recorder: the clip it writes follows clip-format.md (checked with ClipReader
// and ffprobe), labels/meta/detections contents, and its errors (unwritable
// folder, a full disk, stop without start, start twice).
#include "activelight/agent/recorder.h"

#include "activelight/media/clip.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace activelight::agent {
namespace {

namespace fs = std::filesystem;

class TempRoot {
public:
    TempRoot()
        : path_(fs::temp_directory_path() /
                ("recorder-test-" + std::to_string(::getpid()) + "-" +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name()))
    {
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    ~TempRoot() { fs::remove_all(path_); }
    const std::string& path() const { return path_; }

private:
    std::string path_;
};

std::string readText(const std::string& path)
{
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> out;
    std::stringstream ss(text);
    for (std::string line; std::getline(ss, line);) {
        out.push_back(line);
    }
    return out;
}

std::string runCommand(const std::string& command)
{
    std::string out;
    if (FILE* pipe = ::popen(command.c_str(), "r")) {
        char buf[512];
        while (std::fgets(buf, sizeof buf, pipe) != nullptr) {
            out += buf;
        }
        ::pclose(pipe);
    }
    return out;
}

// A camera frame with a distinct JPEG per index (so frame order is checkable).
CapturedFrame cameraFrame(int index, bool truth, bool obstacle = false)
{
    CapturedFrame f;
    f.index = static_cast<std::uint64_t>(100 + index);
    f.captureUs = 1'700'000'000'000'000LL + index * 100'000LL;  // 10 fps
    f.width = 320;
    f.height = 240;
    cv::Mat image(240, 320, CV_8UC3, cv::Scalar(index * 10 % 256, 80, 160));
    f.jpeg = media::encodeJpeg(image, 70).value();
    f.truthKnown = truth;
    f.truthObstacle = obstacle;
    f.truthKind = obstacle ? "positive" : "none";
    if (obstacle) {
        f.truthDistanceM = 2.5 - 0.1 * index;
    }
    return f;
}

proto::Detection detection(int index, bool obstacle)
{
    proto::Detection d;
    d.set_detector("lattice");
    d.set_ready(index >= 2);
    d.set_obstacle(obstacle);
    d.set_kind(obstacle ? proto::OBSTACLE_KIND_POSITIVE : proto::OBSTACLE_KIND_NONE);
    d.set_confidence(obstacle ? 0.75F : 0.0F);
    if (obstacle) {
        d.set_has_distance(true);
        d.set_distance_m(2.25);
        d.set_side("left");
    }
    d.set_detect_ms(1.5);
    return d;
}

TEST(Recorder, WritesAClipThatFollowsTheClipFormat)
{
    TempRoot root;
    Recorder recorder(root.path(), 4, "sim://demo \"quoted\"");
    ASSERT_TRUE(recorder.start("run1", 10.0, 65, 40));
    std::vector<std::string> jpegs;
    for (int i = 0; i < 8; ++i) {
        const bool obstacle = i >= 5;
        CapturedFrame f = cameraFrame(i, true, obstacle);
        jpegs.push_back(f.jpeg);
        recorder.write(f, f.jpeg, detection(i, obstacle));
    }
    const RecorderStateInfo during = recorder.state();
    EXPECT_TRUE(during.recording);
    EXPECT_EQ(during.frames, 8U);
    EXPECT_NEAR(during.durationS, 0.7, 1e-9);
    ASSERT_TRUE(recorder.stop());
    EXPECT_FALSE(recorder.state().recording);

    const std::string dir = root.path() + "/run1";
    auto reader = media::ClipReader::open(dir);
    ASSERT_TRUE(reader) << reader.error();
    EXPECT_EQ((*reader)->meta().fps, 10.0);
    EXPECT_EQ((*reader)->meta().width, 320);
    EXPECT_EQ((*reader)->meta().height, 240);
    EXPECT_EQ((*reader)->meta().calibrationFrames, 4);
    EXPECT_EQ((*reader)->meta().jpegQuality, 65) << "the camera's settings";
    EXPECT_EQ((*reader)->meta().colourLevel, 40);
    std::string jpeg;
    for (const auto& expected : jpegs) {
        auto more = (*reader)->nextJpeg(jpeg);
        ASSERT_TRUE(more && *more);
        EXPECT_EQ(jpeg, expected) << "the camera's JPEG is stored untouched";
    }
    auto end = (*reader)->nextJpeg(jpeg);
    ASSERT_TRUE(end);
    EXPECT_FALSE(*end);

    // labels.csv: one row per frame, in order, t_s on the constant frame rate.
    const auto* labels = (*reader)->labels();
    ASSERT_NE(labels, nullptr);
    ASSERT_EQ(labels->size(), 8U);
    for (int i = 0; i < 8; ++i) {
        const media::LabelRow& row = (*labels)[static_cast<std::size_t>(i)];
        EXPECT_EQ(row.frame, i);
        EXPECT_NEAR(row.tS, i * 0.1, 1e-9);
        EXPECT_EQ(row.obstacle, i >= 5);
        EXPECT_EQ(row.kind, i >= 5 ? "positive" : "none");
        EXPECT_EQ(row.distanceM.has_value(), i >= 5);
    }
    EXPECT_EQ(lines(readText(dir + "/labels.csv")).front(), "frame,t_s,obstacle,kind,distance_m");

    // meta.json: the contract's keys plus where the clip came from.
    const auto meta = nlohmann::json::parse(readText(dir + "/meta.json"));
    for (const char* key : {"fps", "width", "height", "calibration_frames", "jpeg_quality", "colour_level"}) {
        EXPECT_TRUE(meta.contains(key)) << key;
    }
    EXPECT_EQ(meta.value("recorded_by", ""), "activelight-agent");
    EXPECT_EQ(meta.value("source", ""), "sim://demo \"quoted\"");

    // video.avi as any FFmpeg tool sees it: MJPEG, constant 10 fps, 8 frames.
    const std::string probe = runCommand("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                                         "stream=codec_name,width,height,r_frame_rate,nb_read_frames -of csv=p=0 '" +
                                         dir + "/video.avi'");
    EXPECT_EQ(probe, "mjpeg,320,240,10/1,8\n");
}

TEST(Recorder, DetectionsFileHasOneRowPerFrame)
{
    TempRoot root;
    Recorder recorder(root.path(), 2, "cam");
    ASSERT_TRUE(recorder.start("dets", 10.0));
    for (int i = 0; i < 3; ++i) {
        CapturedFrame f = cameraFrame(i, false);
        recorder.write(f, f.jpeg, detection(i, i == 2));
    }
    ASSERT_TRUE(recorder.stop());
    const auto rows = lines(readText(root.path() + "/dets/detections.csv"));
    ASSERT_EQ(rows.size(), 4U);
    EXPECT_EQ(rows[0], "frame,t_s,capture_time_us,detector,ready,obstacle,kind,confidence,distance_m,side,detect_ms");
    EXPECT_EQ(rows[1], "0,0.000,1700000000000000,lattice,0,0,none,0.000,,,1.500");
    EXPECT_EQ(rows[3], "2,0.200,1700000000200000,lattice,1,1,positive,0.750,2.250000,left,1.500");
    EXPECT_FALSE(fs::exists(root.path() + "/dets/labels.csv")) << "a live camera has no ground truth";
    auto reader = media::ClipReader::open(root.path() + "/dets");
    ASSERT_TRUE(reader) << reader.error();
    EXPECT_EQ((*reader)->labels(), nullptr);
}

TEST(Recorder, StopWithoutStartIsAnError)
{
    TempRoot root;
    Recorder recorder(root.path(), 10, "cam");
    const Status s = recorder.stop();
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("not recording"), std::string::npos) << s.message();
    EXPECT_FALSE(recorder.state().recording);
}

TEST(Recorder, StartTwiceKeepsTheFirstRecording)
{
    TempRoot root;
    Recorder recorder(root.path(), 10, "cam");
    ASSERT_TRUE(recorder.start("first", 5.0));
    const Status again = recorder.start("second", 5.0);
    ASSERT_FALSE(again);
    EXPECT_NE(again.message().find("already recording 'first'"), std::string::npos) << again.message();
    CapturedFrame f = cameraFrame(0, false);
    recorder.write(f, f.jpeg, detection(0, false));
    EXPECT_EQ(recorder.state().clipName, "first");
    ASSERT_TRUE(recorder.stop());
    EXPECT_TRUE(media::isClipDir(root.path() + "/first"));
    EXPECT_FALSE(fs::exists(root.path() + "/second"));
}

TEST(Recorder, RefusesBadNamesAndExistingFolders)
{
    TempRoot root;
    Recorder recorder(root.path(), 10, "cam");
    for (const std::string& bad : std::vector<std::string>{"../escape", "a/b", "..", ".", std::string(129, 'x')}) {
        const Status s = recorder.start(bad, 5.0);
        EXPECT_FALSE(s) << bad;
        EXPECT_NE(s.message().find("plain folder name"), std::string::npos) << s.message();
    }
    EXPECT_FALSE(recorder.start("q", 5.0, 0, 100)) << "quality below 1";
    EXPECT_FALSE(recorder.start("q", 5.0, 70, 101)) << "colour level above 100";
    fs::create_directories(root.path() + "/taken");
    const Status s = recorder.start("taken", 5.0);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("exists already"), std::string::npos) << s.message();
    EXPECT_TRUE(recorder.start("", 5.0)) << "an empty name is timestamped";
    EXPECT_EQ(recorder.state().clipName.rfind("rec-", 0), 0U) << recorder.state().clipName;
    EXPECT_TRUE(fs::is_directory(recorder.state().clipDir)) << "created at start";
    EXPECT_TRUE(recorder.stop());
    EXPECT_FALSE(fs::exists(recorder.state().clipDir)) << "a recording without frames leaves no folder";
}

TEST(Recorder, UnwritableFolderIsAClearErrorAndTheRecorderStaysUsable)
{
    TempRoot root;
    const std::string file = root.path() + "/not-a-dir";
    std::ofstream(file) << "x";
    Recorder recorder(file + "/clips", 10, "cam");  // a path through a regular file
    const Status s = recorder.start("run", 5.0);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("cannot create clip folder"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(file), std::string::npos) << s.message();
    EXPECT_FALSE(recorder.state().recording);
    CapturedFrame f = cameraFrame(0, false);
    recorder.write(f, f.jpeg, detection(0, false));  // frames keep coming: ignored
    EXPECT_EQ(recorder.state().frames, 0U);
}

// A full disk as the process sees it: writes past RLIMIT_FSIZE fail (EFBIG).
class FileSizeLimit {
public:
    explicit FileSizeLimit(rlim_t bytes)
    {
        ::getrlimit(RLIMIT_FSIZE, &saved_);
        previousHandler_ = std::signal(SIGXFSZ, SIG_IGN);
        rlimit limit = saved_;
        limit.rlim_cur = bytes;
        ok_ = ::setrlimit(RLIMIT_FSIZE, &limit) == 0;
    }
    ~FileSizeLimit()
    {
        ::setrlimit(RLIMIT_FSIZE, &saved_);
        std::signal(SIGXFSZ, previousHandler_);
    }
    bool ok() const { return ok_; }

private:
    rlimit saved_{};
    void (*previousHandler_)(int) = nullptr;
    bool ok_ = false;
};

TEST(Recorder, FullDiskStopsTheRecordingWithAClearError)
{
    TempRoot root;
    Recorder recorder(root.path(), 10, "cam");
    ASSERT_TRUE(recorder.start("full", 10.0));
    CapturedFrame f = cameraFrame(0, true);
    {
        FileSizeLimit limit(f.jpeg.size() * 5);
        ASSERT_TRUE(limit.ok());
        for (int i = 0; i < 50 && recorder.state().recording; ++i) {
            recorder.write(f, f.jpeg, detection(i, false));
        }
    }
    const RecorderStateInfo state = recorder.state();
    EXPECT_FALSE(state.recording) << "a write error ends the recording";
    EXPECT_LT(state.frames, 50U);
    EXPECT_NE(state.error.find(root.path() + "/full"), std::string::npos) << state.error;
    EXPECT_NE(state.error.find("too large"), std::string::npos) << state.error;  // EFBIG, as ENOSPC would name itself
    const Status stop = recorder.stop();
    ASSERT_FALSE(stop);
    EXPECT_NE(stop.message().find(state.error), std::string::npos) << stop.message();

    // The frames written before the failure are a readable clip, and the
    // next recording works once there is room again.
    auto reader = media::ClipReader::open(root.path() + "/full");
    ASSERT_TRUE(reader) << reader.error();
    ASSERT_TRUE(recorder.start("after", 10.0));
    recorder.write(f, f.jpeg, detection(0, false));
    EXPECT_TRUE(recorder.stop());
    EXPECT_TRUE(recorder.state().error.empty()) << recorder.state().error;
}

}  // namespace
}  // namespace activelight::agent
