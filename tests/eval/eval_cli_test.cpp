// The activelight-eval binary: command-line errors, directory search, the
// per-method frames CSV and JSON on clips written with ClipWriter; distances
// and dot heights on clips rendered by activelight-sim.
#include "activelight/media/clip.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>

#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;
using activelight::media::ClipMeta;
using activelight::media::ClipWriter;
using activelight::media::LabelRow;

class TempDir {
public:
    TempDir()
    {
        std::string pattern = (fs::temp_directory_path() / "activelight-eval-XXXXXX").string();
        if (mkdtemp(pattern.data()) == nullptr) {
            throw std::runtime_error("cannot create a temporary folder");
        }
        path_ = pattern;
    }
    ~TempDir()
    {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string sub(const std::string& name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

struct Result {
    int exitCode = -1;
    std::string out;
    std::string err;
};

std::string readFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Result runEval(const TempDir& tmp, const std::string& args)
{
    const std::string errPath = tmp.sub("stderr.txt");
    const std::string command = std::string(ACTIVELIGHT_EVAL_BINARY) + " " + args + " 2>" + errPath;
    Result result;
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) {
        return result;
    }
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) {
        result.out.append(buffer, n);
    }
    const int status = pclose(pipe);
    result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.err = readFile(errPath);
    return result;
}

// A 20x20 red dot lattice on dark ground; from `obstacleFrom` on, the dots of
// the central columns shift up as if struck by a box.
cv::Mat latticeFrame(int frame, int obstacleFrom, cv::RNG& rng)
{
    cv::Mat image(240, 320, CV_8UC3);
    rng.fill(image, cv::RNG::NORMAL, cv::Scalar::all(25), cv::Scalar::all(4));
    for (int r = 0; r < 20; ++r) {
        for (int c = 0; c < 20; ++c) {
            const double y = 60 + r * 8.0;
            const double half = 80 + r * 3.0;
            double x = 160 - half + c * (2 * half / 19.0);
            const bool struck = frame >= obstacleFrom && c >= 7 && c <= 12 && r >= 8 && r <= 14;
            cv::circle(image, cv::Point(static_cast<int>(x), static_cast<int>(y - (struck ? 12 : 0))), 2,
                       cv::Scalar(40, 40, 250), cv::FILLED);
        }
    }
    return image;
}

void writeClip(const std::string& dir, int frames, int obstacleFrom, bool withLabels = true)
{
    ClipMeta meta;
    meta.calibrationFrames = 5;
    meta.scenarioJson = R"({"obstacle":"box","surface":"indoor","lighting":"dark","speed_kmh":5})";
    auto writer = ClipWriter::create(dir, meta);
    ASSERT_TRUE(writer.hasValue()) << writer.error();
    cv::RNG rng(7);
    for (int i = 0; i < frames; ++i) {
        ASSERT_TRUE((*writer)->write(latticeFrame(i, obstacleFrom, rng)).isOk());
        if (withLabels) {
            LabelRow row;
            row.frame = i;
            row.tS = i / meta.fps;
            row.obstacle = i >= obstacleFrom;
            row.kind = row.obstacle ? "positive" : "none";
            if (row.obstacle) {
                row.distanceM = 2.4;
            }
            (*writer)->addLabel(row);
        }
    }
    ASSERT_TRUE((*writer)->close().isOk());
}

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> out;
    std::stringstream stream(text);
    for (std::string line; std::getline(stream, line);) {
        out.push_back(line);
    }
    return out;
}

TEST(EvalCli, HelpDescribesTheOptions)
{
    TempDir tmp;
    const Result result = runEval(tmp, "--help");
    EXPECT_EQ(result.exitCode, 0);
    for (const char* option : {"--method", "--profile", "--rig", "--frames-csv", "--json", "--jobs", "--height-band",
                               "--relief-surfaces"}) {
        EXPECT_NE(result.out.find(option), std::string::npos) << option;
    }
}

TEST(EvalCli, UnknownMethodIsAnError)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 8, 6);
    const Result result = runEval(tmp, "--method nosuch " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("unknown method 'nosuch'"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("camshift"), std::string::npos) << result.err;
}

TEST(EvalCli, MissingClipIsAnError)
{
    TempDir tmp;
    const Result result = runEval(tmp, "--method camshift " + tmp.sub("nothing"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find(tmp.sub("nothing") + ": no such clip or directory"), std::string::npos) << result.err;
}

TEST(EvalCli, DirectoryWithoutClipsIsAnError)
{
    TempDir tmp;
    fs::create_directories(tmp.sub("empty/sub"));
    const Result result = runEval(tmp, "--method camshift " + tmp.sub("empty"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("no clips found"), std::string::npos) << result.err;
}

TEST(EvalCli, DirectorySearchFollowsLinkedClipFoldersOnce)
{
    TempDir tmp;
    writeClip(tmp.sub("store/linked"), 8, 6);
    writeClip(tmp.sub("set/real"), 8, 6);
    fs::create_directory_symlink(tmp.sub("store/linked"), tmp.sub("set/linked"));
    fs::create_directory_symlink(tmp.sub("store"), tmp.sub("set/store_again"));  // the same clip
    fs::create_directory_symlink(tmp.sub("set"), tmp.sub("set/loop"));           // a cycle
    const Result result =
        runEval(tmp, "--quiet --method camshift --frames-csv " + tmp.sub("f.csv") + " " + tmp.sub("set"));
    ASSERT_EQ(result.exitCode, 0) << result.err;
    const auto csv = lines(readFile(tmp.sub("f.csv")));
    ASSERT_EQ(csv.size(), 17U);  // header and 8 rows per clip, each clip once
    int linked = 0;
    int real = 0;
    for (size_t i = 1; i < csv.size(); ++i) {
        linked += csv[i].rfind("linked,", 0) == 0U ? 1 : 0;
        real += csv[i].rfind("real,", 0) == 0U ? 1 : 0;
    }
    EXPECT_EQ(linked, 8);
    EXPECT_EQ(real, 8);
}

TEST(EvalCli, BadProfileIsAnError)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 8, 6);
    std::ofstream(tmp.sub("bad.yaml")) << "camshift: [unclosed\n";
    Result result = runEval(tmp, "--method camshift --profile " + tmp.sub("bad.yaml") + " " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find(tmp.sub("bad.yaml")), std::string::npos) << result.err;
    result = runEval(tmp, "--method camshift --profile " + tmp.sub("missing.yaml") + " " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find(tmp.sub("missing.yaml")), std::string::npos) << result.err;
}

TEST(EvalCli, ProfileValuesAreValidatedAndApplied)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 8, 6);
    const std::string head = "format: activelight-profile\nversion: 1\nname: test\ndetectors:\n  camshift:\n";
    std::ofstream(tmp.sub("range.yaml")) << head << "    segment.hsv.hue_low: 999\n";
    Result result = runEval(tmp, "--quiet --method camshift --profile " + tmp.sub("range.yaml") + " " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find(tmp.sub("range.yaml")), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("segment.hsv.hue_low"), std::string::npos) << result.err;
    std::ofstream(tmp.sub("good.yaml")) << head << "    segment.hsv.hue_low: 170\n";
    result = runEval(tmp, "--quiet --method camshift --profile " + tmp.sub("good.yaml") + " " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 0) << result.err;
    EXPECT_NE(result.out.find("all clips"), std::string::npos);
}

TEST(EvalCli, BadRigIsAnError)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 8, 6);
    const Result result = runEval(tmp, "--method camshift --rig " + tmp.sub("rig.json") + " " + tmp.sub("clip"));
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find(tmp.sub("rig.json")), std::string::npos) << result.err;
}

TEST(EvalCli, ClipWithoutLabelsFailsNamingTheFile)
{
    TempDir tmp;
    writeClip(tmp.sub("set/live"), 8, 6, false);
    writeClip(tmp.sub("set/labelled"), 8, 6);
    const Result result = runEval(tmp, "--quiet --method camshift " + tmp.sub("set"));
    EXPECT_EQ(result.exitCode, 2);
    EXPECT_NE(result.err.find(tmp.sub("set/live") + "/labels.csv: file not found"), std::string::npos)
        << result.err;
    // The labelled clip is still evaluated and reported.
    EXPECT_NE(result.out.find("all clips"), std::string::npos) << result.out;
}

TEST(EvalCli, AllMethodsWriteOneFramesCsvEachAndJson)
{
    TempDir tmp;
    writeClip(tmp.sub("set/a/box_front"), 14, 9);
    writeClip(tmp.sub("set/b/clear_run"), 10, 100);
    const Result result = runEval(tmp, "--method all --jobs 2 --frames-csv " + tmp.sub("out/frames.csv") +
                                           " --json " + tmp.sub("out/report.json") + " " + tmp.sub("set") + "/");
    // The output folder does not exist: refused before any clip is replayed.
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("out/frames.csv: folder " + tmp.sub("out") + " does not exist"), std::string::npos)
        << result.err;

    fs::create_directories(tmp.sub("out"));
    const Result ok = runEval(tmp, "--method all --jobs 2 --frames-csv " + tmp.sub("out/frames.csv") + " --json " +
                                       tmp.sub("out/report.json") + " " + tmp.sub("set") + "/");
    ASSERT_EQ(ok.exitCode, 0) << ok.err;
    const auto report = nlohmann::json::parse(readFile(tmp.sub("out/report.json")));
    const auto methods = report["methods"].get<std::vector<std::string>>();
    ASSERT_FALSE(methods.empty());
    EXPECT_EQ(report["clips"].size(), 2U);
    EXPECT_EQ(report["clips"][0]["name"], "box_front");
    for (const std::string& method : methods) {
        EXPECT_NE(ok.out.find(method), std::string::npos) << method;
        EXPECT_EQ(report["overall"]["methods"][method]["attempts"], 1) << method;
        const auto csv = lines(readFile(tmp.sub("out/frames_" + method + ".csv")));
        ASSERT_EQ(csv.size(), 1U + 14U + 10U) << method;
        EXPECT_EQ(csv[0], "clip,frame,obstacle,kind,ms");
        for (std::size_t i = 1; i < csv.size(); ++i) {
            const bool first = i <= 14;
            const std::string prefix = (first ? "box_front," : "clear_run,") + std::to_string(first ? i - 1 : i - 15) + ",";
            ASSERT_EQ(csv[i].rfind(prefix, 0), 0U) << csv[i];
            std::stringstream fields(csv[i].substr(prefix.size()));
            std::string obstacle;
            std::string kind;
            std::string ms;
            std::getline(fields, obstacle, ',');
            std::getline(fields, kind, ',');
            std::getline(fields, ms, ',');
            EXPECT_TRUE(obstacle == "0" || obstacle == "1") << csv[i];
            EXPECT_TRUE(kind == "none" || kind == "positive" || kind == "negative") << csv[i];
            EXPECT_TRUE(obstacle == "1" || kind == "none") << csv[i];
            EXPECT_GE(std::stod(ms), 0.0) << csv[i];
        }
    }
    EXPECT_FALSE(fs::exists(tmp.sub("out/frames.csv")));
}

TEST(EvalCli, RenderedBoxIsFlaggedFarAheadWithItsDistanceMeasured)
{
    TempDir tmp;
    const std::string clip = tmp.sub("box");
    const std::string render = std::string(ACTIVELIGHT_SIM_BINARY) + " render " + ACTIVELIGHT_BOX_SCENARIO + " " +
                               clip + " --seed 1 >/dev/null 2>&1";
    ASSERT_EQ(std::system(render.c_str()), 0) << render;
    const Result result =
        runEval(tmp, "--quiet --method lattice,camshift --json " + tmp.sub("r.json") + " " + clip);
    ASSERT_EQ(result.exitCode, 0) << result.err;
    EXPECT_NE(result.out.find("Distance ahead of the rover front at the first flagged obstacle frame"),
              std::string::npos)
        << result.out;
    EXPECT_NE(result.out.find("Distance estimate error"), std::string::npos) << result.out;
    const auto report = nlohmann::json::parse(readFile(tmp.sub("r.json")));
    // The lattice detector measures metric distances from the clip's rig.json.
    const auto& lattice = report["clips"][0]["methods"]["lattice"];
    ASSERT_TRUE(lattice["hit"].get<bool>()) << lattice.dump();
    // The box enters the pattern 2-3 m ahead; flagged while more than 1 m away.
    EXPECT_GT(lattice["first_detection_distance_m"].get<double>(), 1.0) << lattice.dump();
    EXPECT_LT(lattice["first_detection_distance_error_m"].get<double>(), 0.15) << lattice.dump();
    EXPECT_EQ(lattice["distance_error"]["samples"], lattice["detected_obstacle_frames"]) << lattice.dump();
    EXPECT_EQ(report["overall"]["methods"]["lattice"]["first_detection_distance"]["samples"], 1);
    // CamShift gives no distance: how far ahead it flagged, but no error.
    const auto& camshift = report["clips"][0]["methods"]["camshift"];
    if (camshift["hit"].get<bool>()) {
        EXPECT_TRUE(camshift["first_detection_distance_m"].is_number()) << camshift.dump();
    }
    EXPECT_TRUE(camshift["first_detection_distance_error_m"].is_null()) << camshift.dump();
    EXPECT_EQ(camshift["distance_error"]["samples"], 0);
    // How each calibrated: the lattice dot by dot (the clear rendered spots
    // index), CamShift its reference; counted per method overall.
    EXPECT_EQ(lattice["calibration_mode"], "spot_lattice") << lattice.dump();
    EXPECT_EQ(camshift["calibration_mode"], "reference") << camshift.dump();
    EXPECT_EQ(report["overall"]["methods"]["lattice"]["calibration_modes"]["spot_lattice"], 1);
    EXPECT_NE(result.out.find("calibrated as (clips per mode)"), std::string::npos) << result.out;
}

TEST(EvalCli, CalibrationFailureScoresAsNoDetection)
{
    TempDir tmp;
    // A black clip: no laser spots to calibrate on.
    ClipMeta meta;
    meta.calibrationFrames = 3;
    auto writer = ClipWriter::create(tmp.sub("dark"), meta);
    ASSERT_TRUE(writer.hasValue()) << writer.error();
    for (int i = 0; i < 8; ++i) {
        ASSERT_TRUE((*writer)->write(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0))).isOk());
        LabelRow row;
        row.frame = i;
        row.tS = i / meta.fps;
        row.obstacle = i >= 6;
        row.kind = row.obstacle ? "negative" : "none";
        (*writer)->addLabel(row);
    }
    ASSERT_TRUE((*writer)->close().isOk());
    const Result result = runEval(tmp, "--quiet --method template --frames-csv " + tmp.sub("f.csv") + " --json " +
                                           tmp.sub("r.json") + " " + tmp.sub("dark"));
    ASSERT_EQ(result.exitCode, 0) << result.err;
    EXPECT_NE(result.err.find("template calibration failed"), std::string::npos) << result.err;
    const auto report = nlohmann::json::parse(readFile(tmp.sub("r.json")));
    EXPECT_EQ(report["overall"]["methods"]["template"]["attempts"], 1);
    EXPECT_EQ(report["overall"]["methods"]["template"]["hits"], 0);
    EXPECT_EQ(report["overall"]["methods"]["template"]["calibration_failures"], 1);
    EXPECT_EQ(report["clips"][0]["methods"]["template"]["calibration_mode"], "none");
    const auto csv = lines(readFile(tmp.sub("f.csv")));
    ASSERT_EQ(csv.size(), 9U);
    for (std::size_t i = 1; i < csv.size(); ++i) {
        EXPECT_EQ(csv[i].rfind("dark," + std::to_string(i - 1) + ",0,none,", 0), 0U) << csv[i];
    }
}

TEST(EvalCli, SingleMethodWritesTheNamedFile)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 10, 7);
    const Result result =
        runEval(tmp, "--quiet --method camshift --frames-csv " + tmp.sub("f.csv") + " " + tmp.sub("clip") + "//");
    ASSERT_EQ(result.exitCode, 0) << result.err;
    const auto csv = lines(readFile(tmp.sub("f.csv")));
    ASSERT_EQ(csv.size(), 11U);
    EXPECT_EQ(csv[1].rfind("clip,0,", 0), 0U) << csv[1];
    EXPECT_NE(result.out.find("Table 5"), std::string::npos);
}

TEST(EvalCli, HeightBandOutOfRangeIsAnError)
{
    TempDir tmp;
    writeClip(tmp.sub("clip"), 8, 6);
    for (const char* band : {"3,2", "-1,2", "2,60", "2", "two,3"}) {
        const Result result = runEval(tmp, std::string("--quiet --method lattice --height-band ") + band + " " +
                                               tmp.sub("clip"));
        EXPECT_EQ(result.exitCode, 1) << band;
        EXPECT_NE(result.err.find("--height-band must be NEAR,FAR in metres ahead of the rover front with 0 <= NEAR "
                                  "< FAR <= 50, got '" +
                                  std::string(band) + "'"),
                  std::string::npos)
            << result.err;
        EXPECT_TRUE(result.out.empty()) << result.out;
    }
}

TEST(EvalCli, RenderedFloorDotHeightsAgainstTheGround)
{
    TempDir tmp;
    {
        std::ofstream scenario(tmp.sub("floor.yaml"));
        scenario << "name: floor\nsurface: indoor\nlighting: dark\nseed: 3\nduration_s: 4\n";
    }
    const std::string clip = tmp.sub("floor");
    const std::string render =
        std::string(ACTIVELIGHT_SIM_BINARY) + " render " + tmp.sub("floor.yaml") + " " + clip + " >/dev/null 2>&1";
    ASSERT_EQ(std::system(render.c_str()), 0) << render;
    const auto heightsOf = [&](const std::string& options, const std::string& target) {
        const Result result =
            runEval(tmp, "--quiet --method lattice,camshift --json " + tmp.sub("r.json") + " " + options + " " + target);
        EXPECT_EQ(result.exitCode, 0) << result.err;
        const auto report = nlohmann::json::parse(readFile(tmp.sub("r.json")));
        return std::make_pair(result.out, report["height_error"]);
    };

    // The clip's rig.json makes the heights metric; every frame after the
    // 10 calibration frames is scored.
    auto [text, heights] = heightsOf("", clip);
    const auto clipReport = nlohmann::json::parse(readFile(tmp.sub("r.json")))["clips"][0];
    const int frames = clipReport["frames"].get<int>() - clipReport["calibration_frames"].get<int>();
    ASSERT_GT(frames, 5) << clipReport.dump();
    EXPECT_NE(text.find("Height error of the found dots 2-3 m ahead on clear frames"), std::string::npos) << text;
    EXPECT_NE(text.find("indoor dark"), std::string::npos) << text;
    const auto& lattice = heights["overall"]["lattice"];
    EXPECT_EQ(lattice["heights"], "metric") << lattice.dump();
    EXPECT_EQ(lattice["frames"], frames) << lattice.dump();
    // Flat floor, lights off: millimetres (the issue's bound is 2 cm).
    EXPECT_LT(lattice["rms_m"].get<double>(), 0.02) << lattice.dump();
    EXPECT_LT(std::abs(lattice["bias_m"].get<double>()), 0.01) << lattice.dump();
    EXPECT_EQ(heights["overall"]["camshift"]["heights"], "none");
    EXPECT_EQ(heights["overall"]["camshift"]["samples"], 0);
    EXPECT_EQ(heights["rows"][0]["value"], "indoor dark");
    EXPECT_EQ(heights["rows"][0]["relief"], false);
    // The simulator's grating bends the rows: the near row lies a little
    // short of 2 m and the far row a little beyond 3 m, so the 2-3 m band
    // holds 18 of the 20 rows; the whole range holds every found dot.
    const int inBand = lattice["samples"].get<int>();
    EXPECT_LE(inBand, 18 * 20 * frames);
    EXPECT_GT(inBand, 17 * 20 * frames);
    auto [wideText, wide] = heightsOf("--height-band 0,50", clip);
    EXPECT_GT(wide["overall"]["lattice"]["samples"].get<int>(), 18 * 20 * frames) << wide.dump();
    EXPECT_NE(wideText.find("found dots 0-50 m ahead"), std::string::npos) << wideText;
    auto [narrowText, narrow] = heightsOf("--height-band 2.4,2.6", clip);
    EXPECT_LT(narrow["overall"]["lattice"]["samples"].get<int>(), inBand / 2) << narrow.dump();
    EXPECT_GT(narrow["overall"]["lattice"]["samples"].get<int>(), 0) << narrow.dump();

    // Marked as a surface with relief of its own.
    auto [reliefText, relief] = heightsOf("--relief-surfaces indoor,mud_rock", clip);
    EXPECT_NE(reliefText.find("indoor dark *"), std::string::npos) << reliefText;
    EXPECT_EQ(relief["rows"][0]["relief"], true);
    EXPECT_EQ(relief["without_relief"]["lattice"]["samples"], 0);
    EXPECT_EQ(relief["relief_surfaces"], nlohmann::json({"indoor", "mud_rock"}));

    // Without the rig the lattice heights are in row spacings: not scored.
    const std::string bare = tmp.sub("bare");
    fs::create_directories(bare);
    for (const char* file : {"video.avi", "labels.csv", "meta.json"}) {
        fs::copy_file(fs::path(clip) / file, fs::path(bare) / file);
    }
    auto [bareText, unscaled] = heightsOf("", bare);
    EXPECT_EQ(unscaled["overall"]["lattice"]["heights"], "normalised") << unscaled.dump();
    EXPECT_EQ(unscaled["overall"]["lattice"]["samples"], 0);
    EXPECT_TRUE(unscaled["overall"]["lattice"]["rms_m"].is_null());
    EXPECT_NE(bareText.find("not metric"), std::string::npos) << bareText;
}

}  // namespace
