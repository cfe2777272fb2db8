// Contact sheet: evenly spaced frames of a scenario tiled into one image, each
// annotated with its frame number and ground truth, for a person to inspect.
#pragma once

#include "activelight/base/status.h"
#include "activelight/sim/scenario.h"

#include <opencv2/core/mat.hpp>

namespace activelight::sim {

// Renders the scenario and tiles `tiles` frames (cols x rows) into one image.
Expected<cv::Mat> renderContactSheet(const Scenario& scenario, int cols = 4, int rows = 3);

}  // namespace activelight::sim
