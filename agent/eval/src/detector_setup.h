// Builds the detector factory the runner uses: registry by name, with the
// --profile parameters applied to each new detector.
#pragma once

#include "clip_runner.h"

#include <string>

namespace activelight::evaltool {

// An error names the profile file and the bad key.
Expected<DetectorFactory> makeDetectorFactory(const std::string& profilePath);

}  // namespace activelight::evaltool
