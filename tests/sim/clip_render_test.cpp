// Rendered clips are valid per the clip format: real ffprobe, the media reader.
#include "clip_render.h"

#include "activelight/media/clip.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>

using namespace activelight;
using namespace activelight::sim;

namespace {

std::string run(const std::string& cmd)
{
    std::array<char, 256> buf{};
    std::string out;
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
    if (!pipe) {
        return out;
    }
    while (fgets(buf.data(), buf.size(), pipe.get())) {
        out += buf.data();
    }
    return out;
}

Scenario shortRun()
{
    Scenario s;
    s.name = "clip_test";
    s.surface = Surface::Road;
    s.lighting = Lighting::Neon;
    s.speedKmh = 10.0;
    s.calibrationFrames = 4;
    s.obstacle.type = ObstacleType::Box;
    s.obstacle.placement = Placement::Front;
    return s;
}

}  // namespace

TEST(ClipRender, FfprobeSeesMjpegWithOneFramePerLabelRow)
{
    const std::string dir = ::testing::TempDir() + "/sim_clip_probe";
    std::filesystem::remove_all(dir);
    ClipStats stats;
    ASSERT_TRUE(renderClip(shortRun(), dir, &stats));
    const std::string probe = run("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                  "stream=codec_name,nb_read_frames,width,height -of csv=p=0 '" +
                                  dir + "/video.avi'");
    auto labels = media::readLabels(dir + "/labels.csv");
    ASSERT_TRUE(labels) << labels.error();
    EXPECT_EQ(probe, "mjpeg,320,240," + std::to_string(labels->size()) + "\n");
    EXPECT_EQ(static_cast<int>(labels->size()), stats.frames);
    // Calibration frames are clear, the obstacle shows up later, distances shrink.
    for (int i = 0; i < 4; ++i) {
        EXPECT_FALSE((*labels)[static_cast<size_t>(i)].obstacle);
    }
    EXPECT_GE(stats.obstacleFrames, 2);
    double last = 1e9;
    for (const auto& row : *labels) {
        if (row.obstacle) {
            EXPECT_EQ(row.kind, "positive");
            EXPECT_LE(*row.distanceM, last + 0.05);
            last = *row.distanceM;
        }
    }
}

TEST(ClipRender, MetaCarriesScenarioAndJpegQualityAndReaderDecodesAll)
{
    const std::string dir = ::testing::TempDir() + "/sim_clip_meta";
    std::filesystem::remove_all(dir);
    Scenario s = shortRun();
    s.camera.compression = 60;
    ASSERT_TRUE(renderClip(s, dir));
    auto reader = media::ClipReader::open(dir);
    ASSERT_TRUE(reader) << reader.error();
    const media::ClipMeta& m = (*reader)->meta();
    EXPECT_EQ(m.jpegQuality, 40);
    EXPECT_EQ(m.calibrationFrames, 4);
    for (const char* key : {"\"surface\":\"road\"", "\"lighting\":\"neon\"", "\"obstacle\":\"box\"",
                            "\"kind\":\"positive\"", "\"placement\":\"front\"", "\"speed_kmh\":10",
                            "\"compression\":60", "\"colour_level\":100", "\"fps\":5",
                            "\"resolution\":\"320x240\"", "\"seed\":1", "\"vibration\":1"}) {
        EXPECT_NE(m.scenarioJson.find(key), std::string::npos) << key << " in " << m.scenarioJson;
    }
    cv::Mat frame;
    int n = 0;
    for (;;) {
        auto more = (*reader)->next(frame);
        ASSERT_TRUE(more) << more.error();
        if (!*more) {
            break;
        }
        EXPECT_EQ(frame.cols, 320);
        ++n;
    }
    EXPECT_EQ(n, static_cast<int>((*reader)->labels()->size()));
    EXPECT_TRUE(std::filesystem::exists(dir + "/rig.json"));
    EXPECT_TRUE(std::filesystem::exists(dir + "/scenario.yaml"));
}

TEST(ClipRender, ObstacleDuringCalibrationIsAnError)
{
    Scenario s = shortRun();
    s.speedKmh = 2.0;
    s.obstacle.distanceM = 2.5;  // inside the pattern from the first frame
    const Status st = renderClip(s, ::testing::TempDir() + "/sim_clip_bad");
    ASSERT_FALSE(st);
    EXPECT_NE(st.message().find("calibration frame 0"), std::string::npos);
}
