// Speed of the segmentation methods and the thesis' four detectors per frame
// (one core, decode excluded), at 320x240 and 640x480, on synthetic scenes.
#include "activelight/vision/detector.h"
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"
#include "template_match.h"

#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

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
BENCHMARK_CAPTURE(detectorBench, camshift_hsv, "camshift", "hsv")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectorBench, template, "template")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
// Exactly 20 frames, for instruction counts under callgrind.
BENCHMARK_CAPTURE(detectorBench, template_20_frames, "template")->Arg(320)->Arg(640)->Iterations(20)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(templateMatchBench, direct, true)->ArgsProduct({{320, 640}, {2, 4, 6, 8, 10, 12}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(templateMatchBench, dft, false)->ArgsProduct({{320, 640}, {2, 4, 6, 8, 10, 12}})->Unit(benchmark::kMillisecond);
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
