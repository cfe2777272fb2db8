// lattice_bench: per-frame time of the lattice detector and of a plain OpenCV
// CamShift pipeline (HSV conversion, inRange, back-projection, CamShift) on
// the same decoded frames, at 320x240 and 640x480; and the accuracy and cost
// of each vibration estimator on frames with known shifts. With
// LATTICE_BENCH_CLIP=DIR (a clip folder as activelight-eval reads it) both
// again on that clip's decoded frames.
#include "activelight/media/clip.h"
#include "activelight/vision/detector.h"
#include "synthetic_scene.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

namespace {

using namespace activelight::vision;

struct Fixture {
    RigCalibration rig;
    std::vector<cv::Mat> calibration;
    std::vector<cv::Mat> frames;       // decoded, vibrating, some with obstacles
    std::vector<cv::Point2f> shifts;   // known camera shake of each frame
};

// JPEG quality 70 (Axis compression 30), shaken by up to 3 px.
const Fixture& fixture(int width)
{
    static std::map<int, Fixture> cache;
    auto it = cache.find(width);
    if (it != cache.end()) {
        return it->second;
    }
    Fixture f;
    f.rig = test::makeRig(width, width * 3 / 4);
    for (int i = 0; i < 8; ++i) {
        test::RenderOptions o;
        o.seed = 200U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        f.calibration.push_back(test::renderScene(f.rig, test::flatGround(), o));
    }
    for (int i = 0; i < 16; ++i) {
        test::RenderOptions o;
        o.seed = 300U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        o.shift = cv::Point2f(3.0F * std::sin(0.9F * static_cast<float>(i)), 3.0F * std::cos(1.7F * static_cast<float>(i)));
        auto field = test::withRoughness(test::flatGround(), 0.01, static_cast<unsigned>(i));
        if (i % 4 == 3) {
            field = test::withBox(field, 2.5, 2.8, -0.2, 0.1, 0.15);
        }
        f.frames.push_back(test::renderScene(f.rig, field, o));
        f.shifts.push_back(o.shift);
    }
    return cache.emplace(width, std::move(f)).first->second;
}

std::unique_ptr<Detector> calibratedLattice(const Fixture& f, const char* method)
{
    auto detector = createDetector("lattice").value();
    (void)detector->setRigCalibration(f.rig);
    (void)detector->setParams({{"vibration.method", std::string(method)}});
    (void)detector->calibrate(f.calibration);
    return detector;
}

void BM_Lattice(benchmark::State& state)
{
    const Fixture& f = fixture(static_cast<int>(state.range(0)));
    auto detector = calibratedLattice(f, "meanshift");
    size_t k = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(detector->detect(f.frames[k++ % f.frames.size()]));
    }
}

// The fastest of a run's repetitions: on a shared machine other work only
// ever adds time, so the minimum of many short repetitions is the steadier
// figure (the median of five long ones moves with the load).
double fastest(const std::vector<double>& v)
{
    return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}

// The thesis' CamShift chain, as a plain OpenCV user would write it.
void camShiftPipeline(benchmark::State& state, const Fixture& f)
{
    cv::Mat hsv;
    cv::Mat mask;
    cv::cvtColor(f.calibration.front(), hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(0, 60, 80), cv::Scalar(12, 255, 255), mask);
    const int channels[] = {0};
    const int histSize[] = {30};
    const float hueRange[] = {0, 180};
    const float* ranges[] = {hueRange};
    cv::Mat hist;
    cv::calcHist(&hsv, 1, channels, mask, hist, 1, histSize, ranges);
    cv::normalize(hist, hist, 0, 255, cv::NORM_MINMAX);
    const cv::Rect start = cv::boundingRect(mask);
    cv::Mat backProject;
    size_t k = 0;
    for (auto _ : state) {
        cv::cvtColor(f.frames[k++ % f.frames.size()], hsv, cv::COLOR_BGR2HSV);
        cv::inRange(hsv, cv::Scalar(0, 60, 80), cv::Scalar(12, 255, 255), mask);
        cv::calcBackProject(&hsv, 1, channels, hist, backProject, ranges);
        backProject &= mask;
        cv::Rect window = start;
        benchmark::DoNotOptimize(
            cv::CamShift(backProject, window, cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 10, 1)));
    }
}

void BM_CamShiftPipeline(benchmark::State& state)
{
    camShiftPipeline(state, fixture(static_cast<int>(state.range(0))));
}

// A recorded clip's frames, decoded: its calibration frames, and every frame
// (the calibration frames first, as activelight-eval replays them after
// calibrating), with the rig calibration the clip folder holds.
struct ClipFixture {
    Fixture frames;
    bool rig = false;
};

activelight::Expected<ClipFixture> loadClip(const std::string& dir)
{
    auto opened = activelight::media::ClipReader::open(dir);
    if (!opened) {
        return opened.status();
    }
    activelight::media::ClipReader& reader = **opened;
    ClipFixture clip;
    cv::Mat frame;
    while (true) {
        auto more = reader.next(frame);
        if (!more) {
            return more.status();
        }
        if (!*more) {
            break;
        }
        clip.frames.frames.push_back(frame.clone());
    }
    const auto calibration = static_cast<size_t>(std::max(reader.meta().calibrationFrames, 1));
    if (clip.frames.frames.size() <= calibration) {
        return activelight::Status::error(dir + ": no frames after the calibration frames");
    }
    clip.frames.calibration.assign(clip.frames.frames.begin(),
                                   clip.frames.frames.begin() + static_cast<std::ptrdiff_t>(calibration));
    for (const char* name : {"rig.json", "rig.yaml"}) {
        const std::string path = (std::filesystem::path(dir) / name).string();
        if (std::filesystem::is_regular_file(path)) {
            auto rig = loadRigCalibration(path);
            if (!rig) {
                return rig.status();
            }
            clip.frames.rig = *rig;
            clip.rig = true;
            break;
        }
    }
    return clip;
}

// The detector on the clip's frames in turn (from the last back to the
// first), calibrated as activelight-eval calibrates it.
void latticeOnClip(benchmark::State& state, const ClipFixture& clip)
{
    auto detector = createDetector("lattice").value();
    if (clip.rig) {
        (void)detector->setRigCalibration(clip.frames.rig);
    }
    if (!detector->calibrate(clip.frames.calibration)) {
        state.SkipWithError("the clip's calibration failed");
        return;
    }
    const std::vector<cv::Mat>& frames = clip.frames.frames;
    size_t k = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(detector->detect(frames[k++ % frames.size()]));
    }
}

void registerClipBenchmarks(const std::string& dir)
{
    auto loaded = loadClip(dir);
    if (!loaded) {
        std::fprintf(stderr, "LATTICE_BENCH_CLIP: %s\n", loaded.error().c_str());
        std::exit(2);
    }
    static const ClipFixture clip = std::move(*loaded);
    const auto lattice = [](benchmark::State& state) { latticeOnClip(state, clip); };
    const auto camShift = [](benchmark::State& state) { camShiftPipeline(state, clip.frames); };
    benchmark::RegisterBenchmark("BM_LatticeClip", lattice)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(5)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark("BM_CamShiftPipelineClip", camShift)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(5)
        ->ReportAggregatesOnly(true);
    // Every frame of the clip once, for instruction counts (valgrind as for BM_LatticeCount).
    benchmark::RegisterBenchmark("BM_LatticeClipCount", lattice)
        ->Iterations(static_cast<benchmark::IterationCount>(clip.frames.frames.size()))
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("BM_LatticeClipMin", lattice)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(0.004)
        ->Repetitions(100)
        ->ComputeStatistics("min", fastest)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark("BM_CamShiftPipelineClipMin", camShift)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(0.004)
        ->Repetitions(100)
        ->ComputeStatistics("min", fastest)
        ->ReportAggregatesOnly(true);
}

// Cost and accuracy of each coarse vibration estimator (robust refinement on).
void BM_Vibration(benchmark::State& state, const char* method)
{
    const Fixture& f = fixture(320);
    auto detector = calibratedLattice(f, method);
    double error = 0.0;
    int count = 0;
    int alarms = 0;
    size_t k = 0;
    for (auto _ : state) {
        const size_t i = k++ % f.frames.size();
        const Detection d = detector->detect(f.frames[i]);
        if (i % 4 != 3) {
            error += std::hypot(d.pose.shift.x - f.shifts[i].x, d.pose.shift.y - f.shifts[i].y);
            alarms += d.obstacle ? 1 : 0;
            ++count;
        }
    }
    state.counters["shift_error_px"] = count > 0 ? error / count : 0.0;
    state.counters["clear_alarms"] = alarms;
}

}  // namespace

BENCHMARK(BM_Lattice)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
// A fixed count for instruction counts: every bench frame twice. Under
// valgrind --tool=callgrind --toggle-collect='*LatticeDetector::detect*'
// the total divided by 32 is the instructions per frame.
BENCHMARK(BM_Lattice)->Name("BM_LatticeCount")->Arg(320)->Arg(640)->Iterations(32)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CamShiftPipeline)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
// Both again as 100 repetitions of at least 4 ms each, with their fastest
// (`_min`): --benchmark_filter='BM_(Lattice|CamShiftPipeline)Min/'.
BENCHMARK(BM_Lattice)->Name("BM_LatticeMin")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)->MinTime(0.004)
    ->Repetitions(100)->ComputeStatistics("min", fastest)->ReportAggregatesOnly(true);
BENCHMARK(BM_CamShiftPipeline)->Name("BM_CamShiftPipelineMin")->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond)
    ->MinTime(0.004)->Repetitions(100)->ComputeStatistics("min", fastest)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(BM_Vibration, meanshift, "meanshift")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Vibration, phase, "phase")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Vibration, previous, "previous")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Vibration, none, "none")->Unit(benchmark::kMillisecond);

int main(int argc, char** argv)
{
    if (const char* clip = std::getenv("LATTICE_BENCH_CLIP"); clip != nullptr && *clip != '\0') {
        registerClipBenchmarks(clip);
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
        return 1;
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
