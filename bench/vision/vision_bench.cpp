// Speed of the segmentation methods and the thesis' four detectors per frame
// (one core, decode excluded), at 320x240 and 640x480, on synthetic scenes and
// on runs of the simulator's thesis matrix (what activelight-eval sees).
#include "activelight/sim/matrix.h"
#include "activelight/sim/renderer.h"
#include "activelight/vision/detector.h"
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"
#include "template_match.h"

#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <memory>
#include <string>

namespace {

using namespace activelight::vision;
using namespace activelight::vision::testing;

Scene sceneOf(int width, bool obstacle)
{
    Scene s = obstacle ? box() : flat();
    s.size = cv::Size(width, width * 3 / 4);
    s.shift = {1.5F, -1.0F};
    return s;
}

// `segmentation`: a segment.method other than the detector's default, or null.
void detectorBench(benchmark::State& state, const char* name, const char* segmentation = nullptr)
{
    cv::setNumThreads(1);
    const int width = static_cast<int>(state.range(0));
    auto created = createDetector(name);
    if (!created) {
        state.SkipWithError(created.error().c_str());
        return;
    }
    auto& d = *created;
    if (segmentation != nullptr &&
        !d->setParams({{"segment.method", std::string(segmentation)}}).empty()) {
        state.SkipWithError("segment.method rejected");
        return;
    }
    Scene flatScene = sceneOf(width, false);
    flatScene.shift = {0.0F, 0.0F};
    const auto calibration = calibrationFrames(flatScene);
    if (auto s = d->calibrate(calibration); !s) {
        state.SkipWithError(s.message().c_str());
        return;
    }
    const std::vector<cv::Mat> frames{render(sceneOf(width, false)), render(sceneOf(width, true))};
    size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(d->detect(frames[i++ % frames.size()]));
    }
}

// Runs of the seed-1 thesis matrix as activelight-eval replays them: rendered
// by the simulator, JPEG-compressed at the run's quality and decoded. The
// default-settings box run and obstacle-free runs on textured ground under
// daylight and dusk light and on mud and rock at night (weak laser, textured
// ground, the matrix' wider pattern), at the matrix' 320x240 or re-rendered at
// 640x480. The first calibration_frames frames of a run calibrate.
struct MatrixRun {
    std::vector<cv::Mat> calibration;
    std::vector<cv::Mat> frames;
    activelight::vision::RigCalibration rig;
};

const std::vector<MatrixRun>& matrixRuns(int width)
{
    static std::map<int, std::vector<MatrixRun>> cache;
    auto& runs = cache[width];
    if (!runs.empty()) {
        return runs;
    }
    const std::vector<std::string> wanted{
        "box-front_indoor-dark_5kmh_c30_col100_5fps_320x240_s1",
        "cylinder-front_mud_rock-dark_5kmh_c30_col100_5fps_320x240_s1",
        "none_grass-daylight_4kmh_c30_col100_5fps_320x240_s1",
        "none_road-dusk_8kmh_c30_col100_5fps_320x240_s1"};
    constexpr int kDetectFrames = 16;  // per run, after its calibration frames
    for (activelight::sim::Scenario s : activelight::sim::thesisMatrix(1)) {
        if (std::find(wanted.begin(), wanted.end(), s.folderName()) == wanted.end()) {
            continue;
        }
        s.camera.width = width;
        s.camera.height = width * 3 / 4;
        activelight::sim::FrameSequence seq(s);
        MatrixRun run;
        run.rig = seq.renderer().rig();
        const std::vector<int> quality{cv::IMWRITE_JPEG_QUALITY, s.jpegQuality()};
        std::vector<uchar> jpeg;
        activelight::sim::RenderedFrame rf;
        while (static_cast<int>(run.frames.size()) < kDetectFrames && seq.next(rf)) {
            cv::imencode(".jpg", rf.bgr, jpeg, quality);
            cv::Mat decoded = cv::imdecode(jpeg, cv::IMREAD_COLOR);
            auto& into = static_cast<int>(run.calibration.size()) < s.calibrationFrames
                             ? run.calibration : run.frames;
            into.push_back(decoded);
        }
        runs.push_back(std::move(run));
    }
    return runs;
}

// A detector on the matrix runs: each iteration is the next frame of the next
// run (every run has its own calibrated detector), so the runs' frames mix as
// the eval's clips do.
void matrixBench(benchmark::State& state, const char* name)
{
    cv::setNumThreads(1);
    const int width = static_cast<int>(state.range(0));
    const auto& runs = matrixRuns(width);
    if (runs.empty()) {
        state.SkipWithError("no matrix runs");
        return;
    }
    std::vector<std::unique_ptr<Detector>> detectors;
    for (const auto& run : runs) {
        auto created = createDetector(name);
        if (!created) {
            state.SkipWithError(created.error().c_str());
            return;
        }
        (void)(*created)->setRigCalibration(run.rig);
        if (auto s = (*created)->calibrate(run.calibration); !s) {
            state.SkipWithError(s.message().c_str());
            return;
        }
        detectors.push_back(std::move(*created));
    }
    size_t i = 0;
    for (auto _ : state) {
        const size_t r = i % runs.size();
        const auto& frames = runs[r].frames;
        benchmark::DoNotOptimize(detectors[r]->detect(frames[(i / runs.size()) % frames.size()]));
        ++i;
    }
}

void segmentBench(benchmark::State& state, const char* method)
{
    cv::setNumThreads(1);
    const int width = static_cast<int>(state.range(0));
    SegmentationParams p;
    p.method = method;
    auto s = createSegmenter(p);
    const cv::Mat frame = render(sceneOf(width, false));
    const std::vector<cv::Mat> refs{frame};
    (void)(*s)->learn(refs);
    cv::Mat mask;
    const cv::Rect all(0, 0, frame.cols, frame.rows);
    for (auto _ : state) {
        (*s)->segment(frame, all, mask);
        benchmark::DoNotOptimize(mask.data);
    }
}

void shiftBench(benchmark::State& state)
{
    cv::setNumThreads(1);
    const int width = static_cast<int>(state.range(0));
    auto s = createSegmenter(SegmentationParams{});
    cv::Mat ref;
    cv::Mat now;
    Scene flatScene = sceneOf(width, false);
    flatScene.shift = {0.0F, 0.0F};
    (*s)->segment(render(flatScene), cv::Rect(0, 0, width, width * 3 / 4), ref);
    (*s)->segment(render(sceneOf(width, false)), cv::Rect(0, 0, width, width * 3 / 4), now);
    PatternShiftEstimator e;
    (void)e.setReference(ref, cv::Rect(0, 0, width, width * 3 / 4));
    for (auto _ : state) {
        benchmark::DoNotOptimize(e.estimate(now));
    }
}

// The template detector's correlation alone: the blurred flat-ground pattern of
// a 320x240 (or 640x480) frame over a search window grown by state.range(1)
// pixels on each side, computed directly (`direct`) or by cv::matchTemplate
// (`dft`), ccoeff_normed. Where the two cross sets the direct path's limit.
void templateMatchBench(benchmark::State& state, bool direct)
{
    cv::setNumThreads(1);
    const int width = static_cast<int>(state.range(0));
    const int radius = static_cast<int>(state.range(1));
    auto seg = createSegmenter([] {
        SegmentationParams p;
        p.method = "rgb";
        return p;
    }());
    const cv::Size size(width, width * 3 / 4);
    const cv::Rect all(0, 0, size.width, size.height);
    Scene flatScene = sceneOf(width, false);
    flatScene.shift = {0.0F, 0.0F};
    cv::Mat ref;
    cv::Mat now;
    (*seg)->segment(render(flatScene), all, ref);
    (*seg)->segment(render(sceneOf(width, true)), all, now);
    const double sigma = 0.3 * width / 32.0;  // about 0.3 spot spacings
    cv::GaussianBlur(ref, ref, cv::Size(), sigma);
    cv::GaussianBlur(now, now, cv::Size(), sigma);
    const cv::Rect box = cv::boundingRect(ref);
    const cv::Rect search = cv::Rect(box.x - radius, box.y - radius, box.width + 2 * radius,
                                     box.height + 2 * radius) & all;
    const cv::Mat templ = ref(box).clone();
    const cv::Mat image = now(search);
    activelight::vision::detail::DirectTemplateMatcher matcher;
    matcher.setTemplate(templ);
    cv::Mat result;
    for (auto _ : state) {
        if (direct) {
            matcher.match(image, cv::TM_CCOEFF_NORMED, result);
        } else {
            cv::matchTemplate(image, templ, result, cv::TM_CCOEFF_NORMED);
        }
        benchmark::DoNotOptimize(result.data);
    }
    state.counters["positions"] = static_cast<double>(result.total());
}

}  // namespace

BENCHMARK_CAPTURE(detectorBench, camshift, "camshift")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
// Exactly 20 frames, for instruction counts that do not depend on the load
// (collected instructions / 20 = per frame):
//   valgrind --tool=callgrind --toggle-collect='*ThesisDetector*detect*'
//     activelight_vision_bench --benchmark_filter='camshift_20_frames/320'.
BENCHMARK_CAPTURE(detectorBench, camshift_20_frames, "camshift")->Arg(320)->Arg(640)->Iterations(20)->Unit(benchmark::kMillisecond);
// The same on matrix runs; camshift_64_frames: exactly 64 frames (16 rounds
// over the four runs), for instruction counts under callgrind (collected / 64):
//   valgrind --tool=callgrind --toggle-collect='*ThesisDetector*detect*'
//     activelight_vision_bench --benchmark_filter='matrixBench/camshift_64_frames/320'
BENCHMARK_CAPTURE(matrixBench, camshift, "camshift")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(matrixBench, camshift_64_frames, "camshift")->Arg(320)->Arg(640)->Iterations(64)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, camshift_hsv, "camshift", "hsv")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, template, "template")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
// Exactly 20 frames, for instruction counts under callgrind.
BENCHMARK_CAPTURE(detectorBench, template_20_frames, "template")->Arg(320)->Arg(640)->Iterations(20)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(templateMatchBench, direct, true)->ArgsProduct({{320, 640}, {2, 4, 6, 8, 10, 12}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(templateMatchBench, dft, false)->ArgsProduct({{320, 640}, {2, 4, 6, 8, 10, 12}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, boundary, "boundary")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, flow, "flow")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(matrixBench, template, "template")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(matrixBench, boundary, "boundary")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(matrixBench, flow, "flow")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, threshold, "threshold")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, adaptive, "adaptive")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, rgb, "rgb")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, hsv, "hsv")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, backproject, "backproject")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, contrast, "contrast")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(shiftBench)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
