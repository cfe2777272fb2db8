// Simulator speed: frames rendered per second (render only) and JPEG encoding
// separately, single-threaded, at each Axis resolution.
#include "activelight/sim/renderer.h"
#include "activelight/sim/scenario.h"
#include "activelight/sim/terrain.h"

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include <vector>

namespace {

using namespace activelight::sim;

Scenario benchScenario(int width, Surface surface, Lighting lighting)
{
    Scenario s;
    s.surface = surface;
    s.lighting = lighting;
    s.camera.width = width;
    s.camera.height = width * 3 / 4;
    s.camera.fps = 30;
    s.speedKmh = 5;
    s.obstacle.type = ObstacleType::Box;
    s.obstacle.placement = Placement::Front;
    s.obstacle.distanceM = 3.5;  // in the pattern for part of the run
    s.durationS = 1000.0;
    return s;
}

// Rover driving at 5 km/h, 30 fps: includes terrain window regeneration as it moves.
void renderFrames(benchmark::State& state, Surface surface, Lighting lighting, double speedKmh = 5.0)
{
    cv::setNumThreads(1);
    Scenario s = benchScenario(static_cast<int>(state.range(0)), surface, lighting);
    s.speedKmh = speedKmh;
    Renderer r(s);
    for (auto _ : state) {
        r.advance(1.0 / 30.0);
        RenderedFrame f = r.render();
        benchmark::DoNotOptimize(f.bgr.data);
    }
    state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderIndoorDark(benchmark::State& state) { renderFrames(state, Surface::Indoor, Lighting::Dark); }
void BM_RenderStanding(benchmark::State& state) { renderFrames(state, Surface::Road, Lighting::Neon, 0.0); }
void BM_RenderMudRockDusk(benchmark::State& state) { renderFrames(state, Surface::MudRock, Lighting::Dusk); }

void BM_JpegEncode(benchmark::State& state)
{
    cv::setNumThreads(1);
    Renderer r(benchScenario(static_cast<int>(state.range(0)), Surface::Road, Lighting::Neon));
    const cv::Mat frame = r.render().bgr;
    const std::vector<int> params{cv::IMWRITE_JPEG_QUALITY, 70};
    std::vector<uchar> buf;
    for (auto _ : state) {
        cv::imencode(".jpg", frame, buf, params);
        benchmark::DoNotOptimize(buf.data());
    }
    state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Generating one 6 m x 4 m ground window (heights + texture) at the 320x240 texel size.
void BM_TerrainWindow(benchmark::State& state)
{
    cv::setNumThreads(1);
    const auto surface = static_cast<Surface>(state.range(0));
    Terrain t(surface, 1, 0.0, texelForWidth(320));
    double x = 0.0;
    for (auto _ : state) {
        x += 100.0;  // never overlaps the previous window
        t.ensure(x, x + 6.0, -2.0, 2.0, 0.0, 0.0);
        benchmark::DoNotOptimize(t.texture().data);
    }
    state.SetLabel(toString(surface));
}

}  // namespace

BENCHMARK(BM_TerrainWindow)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderIndoorDark)->Arg(320)->Arg(640)->Arg(1024)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderStanding)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderMudRockDusk)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_JpegEncode)->Arg(320)->Arg(640)->Arg(1024)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
