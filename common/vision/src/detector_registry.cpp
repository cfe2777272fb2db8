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

CalibrationInfo Detector::calibrationInfo() const
{
    CalibrationInfo info;
    if (calibrated()) {
        info.mode = CalibrationMode::Reference;
        info.summary = "'" + name() + "': reference pattern learned from the calibration frames";
    } else {
        info.summary = "not calibrated";
    }
    return info;
}

std::string_view calibrationModeName(CalibrationMode mode)
{
    switch (mode) {
    case CalibrationMode::None:
        return "none";
    case CalibrationMode::Reference:
        return "reference";
    case CalibrationMode::SpotLattice:
        return "spot_lattice";
    case CalibrationMode::RigLattice:
        return "rig_lattice";
    case CalibrationMode::BlockCoded:
        return "block_coded";
    case CalibrationMode::WeakPattern:
        return "weak_pattern";
    }
    return "none";
}

bool degradedCalibration(CalibrationMode mode)
{
    return mode == CalibrationMode::BlockCoded || mode == CalibrationMode::WeakPattern;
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
