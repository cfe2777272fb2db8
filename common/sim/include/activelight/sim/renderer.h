// Renders the laser scene frame by frame: beams ray-cast against the world,
// occlusion as seen from the camera, Gaussian spots with speckle and saturated
// cores over the lit ground texture, auto-gain, sensor noise, colour level.
#pragma once

#include "activelight/sim/ground_truth.h"
#include "activelight/sim/motion.h"
#include "activelight/sim/scenario.h"
#include "activelight/sim/scene.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core.hpp>

#include <array>
#include <memory>
#include <vector>

namespace activelight::sim {

// One beam in one frame.
struct BeamSample {
    bool returned = false;      // the beam struck a surface within range
    bool visible = false;       // the struck point is seen by the camera (not occluded, facing it)
    cv::Vec3d point;            // world frame: struck point, or where the beam crosses z = 0
    cv::Point2d pixel{-1, -1};  // image position (distorted), when visible
    double heightM = 0.0;       // struck point's height over the nominal ground
    bool obstacle = false;      // counts as an obstacle under the clip-format rule
    double forwardM = 0.0;      // rover-frame x of `point`
};

struct RenderedFrame {
    cv::Mat bgr;               // CV_8UC3
    GroundTruth truth;
    double timeS = 0.0;
    double gain = 1.0;         // the camera's auto-gain for this frame
    std::vector<BeamSample> beams;
};

class Renderer {
public:
    explicit Renderer(const Scenario& scenario);

    // Changes resolution / fps / compression / colour level (already validated).
    void setCamera(const CameraParams& camera);
    // Speed (m/s) and steering (rad, left positive) used by following advance() calls.
    void setMotion(double speedMps, double steeringRad);
    // Moves simulated time, the rover and the rig's vibration forward.
    void advance(double dtS);
    // Renders the frame at the current time.
    RenderedFrame render();

    double timeS() const { return time_; }
    const Scenario& scenario() const { return scenario_; }
    const Layout& layout() const { return layout_; }
    const vision::RigCalibration& rig() const { return rig_; }
    const RoverPose& pose() const { return pose_; }
    const Scene& scene() const { return *scene_; }

private:
    struct RigPose {
        cv::Matx33d beamRotation;   // world from rover-frame directions (incl. vibration)
        cv::Vec3d laser;            // world
        cv::Matx33d worldFromCamera;
        cv::Vec3d camera;           // world
    };
    RigPose rigPose(const RoverPose& pose, const std::array<double, 4>& vib) const;
    void rebuildCamera();
    void castBeams(const RigPose& rp, double timeS, std::vector<BeamSample>& out,
                   std::vector<RayHit>* hits) const;
    GroundTruth truthFrom(const std::vector<BeamSample>& beams) const;
    void ensureTerrain(const RigPose& rp);
    void renderBackground(const RigPose& rp, cv::Mat& bg);
    void overlayPrimitives(const RigPose& rp, double timeS);
    void overlayCells(const RigPose& rp);
    void splatSpots(const RigPose& rp, const std::vector<BeamSample>& beams, const std::vector<RayHit>& hits,
                    float weight, cv::RNG& rng);
    void composite(const cv::Vec3f& ambient, cv::RNG& rng, cv::Mat& out);
    void updateGain(const cv::Mat& out);
    bool project(const RigPose& rp, const cv::Vec3d& world, cv::Point2d& px) const;
    cv::Rect imageBounds(const RigPose& rp, const std::vector<cv::Vec3d>& corners) const;
    cv::Vec3f ambientLight(cv::RNG& rng) const;

    Scenario scenario_;
    Layout layout_;
    vision::RigCalibration rig_;
    std::unique_ptr<Scene> scene_;
    RoverPose pose_;
    RoverPose prevPose_;
    Vibration vibration_;
    std::array<double, 4> vib_{};
    std::array<double, 4> prevVib_{};
    double speed_ = 0.0;
    double steering_ = 0.0;
    double time_ = 0.0;
    double gain_ = 1.0;
    long frameIndex_ = 0;
    bool settling_ = false;  // auto-gain settles before the first frame even when fixed

    // Per-camera buffers, rebuilt by rebuildCamera().
    cv::Mat rayX_, rayY_;        // undistorted normalised coordinates per pixel, CV_32F
    cv::Mat mapX_, mapY_;        // texture lookup for this frame, CV_32F
    cv::Mat bg_, bgBlur_;        // ground/obstacle albedo as seen, CV_8UC3
    cv::Mat out_;                // last output image, reused when no longer referenced
    cv::Mat spots_;              // laser light after gain, linear, CV_32FC3
    cv::Rect spotsDirty_;        // region of spots_ that holds non-zero values
    std::vector<cv::Mat> noiseBank_;  // N(0,1) fields, CV_32F, larger than the image
    std::vector<uchar> gammaLut_;     // linear [0,1] -> 8 bit, kLutSize entries
    std::vector<float> linearLut_;    // 8 bit -> linear
};

// The frames of a scenario run, in order: frame k at t = k / fps. The run
// lasts Layout::frames; with an automatic duration it also ends at the first
// clear frame after the obstacle has left the pattern (a rover would not drive
// on over it, and a detector's clear frames should all lie before it).
class FrameSequence {
public:
    explicit FrameSequence(const Scenario& scenario) : renderer_(scenario) {}
    // Renders the next frame; false when the run is over.
    bool next(RenderedFrame& frame);
    int index() const { return index_; }
    Renderer& renderer() { return renderer_; }

private:
    Renderer renderer_;
    int index_ = 0;
    bool struck_ = false;
};

// Ground texture spacing used for an image width (metres).
double texelForWidth(int width);

}  // namespace activelight::sim
