// Internal: one creation function per detector, used by the registry.
#pragma once

#include "activelight/vision/detector.h"

#include <memory>

namespace activelight::vision {

std::unique_ptr<Detector> createLatticeDetector();
std::unique_ptr<Detector> createCamShiftDetector();
std::unique_ptr<Detector> createFlowDetector();
std::unique_ptr<Detector> createBoundaryDetector();
std::unique_ptr<Detector> createTemplateDetector();

}  // namespace activelight::vision
