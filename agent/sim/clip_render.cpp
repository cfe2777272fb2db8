// Clip rendering through the media library's ClipWriter.
#include "clip_render.h"

#include "activelight/media/clip.h"
#include "activelight/sim/renderer.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

namespace activelight::sim {

namespace {

double msSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

media::ClipMeta metaFor(const Scenario& s)
{
    media::ClipMeta meta;
    meta.fps = s.camera.fps;
    meta.width = s.camera.width;
    meta.height = s.camera.height;
    meta.calibrationFrames = s.calibrationFrames;
    meta.jpegQuality = s.jpegQuality();
    meta.colourLevel = s.camera.colourLevel;
    meta.scenarioJson = s.toMetaJson();
    meta.extraJson = "{\"generator\": \"activelight-sim\", \"compression\": " +
                     std::to_string(s.camera.compression) + ", \"rig_calibration\": \"rig.json\"}";
    return meta;
}

}  // namespace

Status renderClip(const Scenario& scenario, const std::string& dir, ClipStats* stats)
{
    FrameSequence seq(scenario);
    if (seq.renderer().layout().frames <= scenario.calibrationFrames) {
        return Status::error(scenario.name + ": the run has " + std::to_string(seq.renderer().layout().frames) +
                             " frames, not more than calibration_frames (" +
                             std::to_string(scenario.calibrationFrames) + "); raise duration_s");
    }
    auto writer = media::ClipWriter::create(dir, metaFor(scenario));
    if (!writer) {
        return writer.status();
    }
    ClipStats local;
    const std::vector<int> params{cv::IMWRITE_JPEG_QUALITY, scenario.jpegQuality()};
    std::vector<uchar> buf;
    RenderedFrame rf;
    for (;;) {
        auto t0 = std::chrono::steady_clock::now();
        const int f = seq.index();
        if (!seq.next(rf)) {
            break;
        }
        local.renderMs += msSince(t0);
        if (f < scenario.calibrationFrames && rf.truth.obstacle) {
            return Status::error(scenario.name + ": an obstacle is struck in calibration frame " +
                                 std::to_string(f) + "; increase obstacle.distance_m or lower calibration_frames");
        }
        t0 = std::chrono::steady_clock::now();
        if (!cv::imencode(".jpg", rf.bgr, buf, params)) {
            return Status::error(dir + ": JPEG encoding failed at frame " + std::to_string(f));
        }
        local.encodeMs += msSince(t0);
        if (auto s = (*writer)->writeJpeg(std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
            !s) {
            return s;
        }
        media::LabelRow row;
        row.frame = f;
        row.tS = rf.timeS;
        row.obstacle = rf.truth.obstacle;
        row.kind = rf.truth.kind;
        if (rf.truth.distanceM) {
            row.distanceM = std::max(0.0, *rf.truth.distanceM);
        }
        local.obstacleFrames += row.obstacle ? 1 : 0;
        ++local.frames;
        (*writer)->addLabel(row);
    }
    if (auto s = (*writer)->close(); !s) {
        return s;
    }
    if (auto s = vision::saveRigCalibration(seq.renderer().rig(), dir + "/rig.json"); !s) {
        return s;
    }
    std::ofstream yaml(dir + "/scenario.yaml");
    yaml << "# Scenario this clip was rendered from (activelight-sim render scenario.yaml OUT).\n"
         << scenarioToYaml(scenario);
    if (!yaml) {
        return Status::error(dir + "/scenario.yaml: cannot write");
    }
    if (stats) {
        *stats = local;
    }
    return Status::ok();
}

Status renderMany(const std::vector<Scenario>& scenarios, const std::string& root, int threads,
                  const std::function<void(const Scenario&, const ClipStats&)>& progress)
{
    cv::setNumThreads(1);  // parallel over clips, not inside OpenCV calls
    std::atomic<size_t> next{0};
    std::mutex mutex;  // guards firstError and the progress callback
    Status firstError;
    auto work = [&] {
        for (size_t i = next++; i < scenarios.size(); i = next++) {
            ClipStats stats;
            const Scenario& s = scenarios[i];
            Status st = renderClip(s, (std::filesystem::path(root) / s.folderName()).string(), &stats);
            std::lock_guard<std::mutex> lock(mutex);
            if (!st) {
                if (firstError) {
                    firstError = st;
                }
                next = scenarios.size();
                return;
            }
            if (progress) {
                progress(s, stats);
            }
        }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, threads); ++t) {
        pool.emplace_back(work);
    }
    for (auto& t : pool) {
        t.join();
    }
    return firstError;
}

}  // namespace activelight::sim
