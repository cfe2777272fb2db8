// The detector factory: one line per detector, default first.
#include "activelight/vision/detector.h"

#include "activelight/vision/rig_calibration.h"
#include "detectors.h"

#include <array>
#include <functional>
#include <utility>

namespace activelight::vision {

namespace {

using Factory = std::unique_ptr<Detector> (*)();

constexpr std::array<std::pair<const char*, Factory>, 5> kRegistry{{
    {"lattice", &createLatticeDetector},
    {"camshift", &createCamShiftDetector},
    {"flow", &createFlowDetector},
    {"boundary", &createBoundaryDetector},
    {"template", &createTemplateDetector},
}};

}  // namespace

Status Detector::setRigCalibration(const RigCalibration& /*rig*/)
{
    return Status::error("detector '" + name() + "' does not use a rig calibration");
}

std::vector<std::string> detectorNames()
{
    std::vector<std::string> names;
    for (const auto& entry : kRegistry) {
        names.emplace_back(entry.first);
    }
    return names;
}

Expected<std::unique_ptr<Detector>> createDetector(const std::string& name)
{
    for (const auto& [registered, factory] : kRegistry) {
        if (name == registered) {
            return factory();
        }
    }
    std::string known;
    for (const auto& entry : kRegistry) {
        known += (known.empty() ? "" : ", ") + std::string(entry.first);
    }
    return Status::error("unknown detector '" + name + "' (known: " + known + ")");
}

}  // namespace activelight::vision
