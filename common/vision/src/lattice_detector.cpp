// The lattice detector (the product's default): per-dot correspondence against
// a reference lattice, vibration compensation, triangulated heights and
// Pathfinder-style hazard rules. This first version only provides the factory.
#include "detectors.h"

#include "activelight/vision/rig_calibration.h"

#include <chrono>

namespace activelight::vision {

namespace {

class LatticeDetector final : public Detector {
public:
    std::string name() const override { return "lattice"; }

    Status calibrate(std::span<const cv::Mat> referenceFrames) override
    {
        if (referenceFrames.empty()) {
            return Status::error("lattice: calibrate needs at least one reference frame");
        }
        return Status::error("lattice: calibration is not implemented yet");
    }

    bool calibrated() const override { return false; }

    Detection detect(const cv::Mat& /*frameBgr*/) override
    {
        Detection detection;
        detection.ready = false;
        return detection;
    }

    cv::Mat lastSegmented() const override { return {}; }
    std::vector<ParamDescriptor> describeParams() const override { return {}; }
    ParamValues params() const override { return {}; }
    std::vector<ParamError> setParams(const ParamValues& values) override
    {
        return validateParams(describeParams(), values);
    }

    Status setRigCalibration(const RigCalibration& /*rig*/) override { return Status::ok(); }
};

}  // namespace

std::unique_ptr<Detector> createLatticeDetector()
{
    return std::make_unique<LatticeDetector>();
}

}  // namespace activelight::vision
