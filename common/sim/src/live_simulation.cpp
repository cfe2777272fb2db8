// LiveSimulation: the renderer behind the agent's sim:// camera.
#include "activelight/sim/live_simulation.h"

#include "activelight/sim/renderer.h"
#include "activelight/sim/scenario.h"

#include "activelight/media/clip.h"

#include <algorithm>
#include <cmath>
#include <exception>

namespace activelight::sim {

namespace {

class LiveSimulationImpl final : public LiveSimulation {
public:
    explicit LiveSimulationImpl(const Scenario& s) : renderer_(s) {}

    double fps() const override { return renderer_.scenario().camera.fps; }
    int width() const override { return renderer_.scenario().camera.width; }
    int height() const override { return renderer_.scenario().camera.height; }

    void setMotion(double speedMps, double steeringRad) override
    {
        if (std::isfinite(speedMps) && std::isfinite(steeringRad)) {
            renderer_.setMotion(std::clamp(speedMps, -5.0, 5.0), std::clamp(steeringRad, -0.6, 0.6));
        }
    }

    Status setCamera(int width, int height, double fps, int compression, int colourLevel) override
    {
        const bool sizeOk = (width == 320 && height == 240) || (width == 640 && height == 480) ||
                            (width == 1024 && height == 768);
        if (!sizeOk) {
            return Status::error("resolution " + std::to_string(width) + "x" + std::to_string(height) +
                                 " not supported: use 320x240, 640x480 or 1024x768");
        }
        if (!(fps >= 1.0 && fps <= 30.0)) {
            return Status::error("fps " + std::to_string(fps) + " out of range [1, 30]");
        }
        if (compression < 0 || compression > 100) {
            return Status::error("compression " + std::to_string(compression) + " out of range [0, 100]");
        }
        if (colourLevel < 0 || colourLevel > 100) {
            return Status::error("colour level " + std::to_string(colourLevel) + " out of range [0, 100]");
        }
        CameraParams c = renderer_.scenario().camera;
        c.width = width;
        c.height = height;
        c.fps = fps;
        c.compression = compression;
        c.colourLevel = colourLevel;
        renderer_.setCamera(c);
        return Status::ok();
    }

    Frame step(double dtS) override
    {
        renderer_.advance(std::isfinite(dtS) ? std::clamp(dtS, 0.0, 10.0) : 0.0);
        RenderedFrame rf = renderer_.render();
        Frame f;
        f.timeS = rf.timeS;
        f.truth = rf.truth;
        // media's libjpeg encoder, so the agent that hosts this camera needs no imgcodecs.
        if (auto jpeg = media::encodeJpeg(rf.bgr, renderer_.scenario().jpegQuality())) {
            f.jpeg = std::move(*jpeg);
        }
        f.bgr = std::move(rf.bgr);
        return f;
    }

    vision::RigCalibration rig() const override { return renderer_.rig(); }

private:
    Renderer renderer_;
};

}  // namespace

Expected<std::unique_ptr<LiveSimulation>> LiveSimulation::open(const std::string& scenario)
{
    auto path = findScenarioFile(scenario);
    if (!path) {
        return path.status();
    }
    auto s = loadScenario(*path);
    if (!s) {
        return s.status();
    }
    try {
        return std::unique_ptr<LiveSimulation>(std::make_unique<LiveSimulationImpl>(*s));
    } catch (const std::exception& e) {
        return Status::error("scenario '" + scenario + "': " + e.what());
    }
}

}  // namespace activelight::sim
