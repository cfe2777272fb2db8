// The boundary detector (thesis chapter 4); being completed: until then it
// reports ready = false.
#include "detectors.h"

namespace activelight::vision {

namespace {

class BoundaryDetector final : public Detector {
public:
    std::string name() const override { return "boundary"; }
    Status calibrate(std::span<const cv::Mat> /*frames*/) override
    {
        return Status::error("boundary: not available yet");
    }
    bool calibrated() const override { return false; }
    Detection detect(const cv::Mat& /*frame*/) override
    {
        Detection d;
        d.ready = false;
        return d;
    }
    cv::Mat lastSegmented() const override { return {}; }
    std::vector<ParamDescriptor> describeParams() const override { return {}; }
    ParamValues params() const override { return {}; }
    std::vector<ParamError> setParams(const ParamValues& /*values*/) override { return {}; }
};

}  // namespace

std::unique_ptr<Detector> createBoundaryDetector()
{
    return std::make_unique<BoundaryDetector>();
}

}  // namespace activelight::vision
