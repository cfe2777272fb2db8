// Speed of the segmentation methods and the thesis' four detectors per frame
// (one core, decode excluded), at 320x240 and 640x480, on synthetic scenes.
#include "activelight/vision/detector.h"
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"

#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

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

}  // namespace

BENCHMARK_CAPTURE(detectorBench, camshift, "camshift")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
// Exactly 20 frames, for instruction counts that do not depend on the load
// (collected instructions / 20 = per frame):
//   valgrind --tool=callgrind --toggle-collect='*ThesisDetector*detect*'
//     activelight_vision_bench --benchmark_filter='camshift_20_frames/320'.
BENCHMARK_CAPTURE(detectorBench, camshift_20_frames, "camshift")->Arg(320)->Arg(640)->Iterations(20)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, camshift_hsv, "camshift", "hsv")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, template, "template")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, boundary, "boundary")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, flow, "flow")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, threshold, "threshold")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, adaptive, "adaptive")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, rgb, "rgb")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, hsv, "hsv")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, backproject, "backproject")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(segmentBench, contrast, "contrast")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(shiftBench)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
