// Detector creation for activelight-eval: the vision registry plus profile parameters.
#include "detector_setup.h"

#include <filesystem>

namespace activelight::evaltool {

Expected<DetectorFactory> makeDetectorFactory(const std::string& profilePath)
{
    if (!profilePath.empty()) {
        std::error_code ec;
        if (!std::filesystem::is_regular_file(profilePath, ec)) {
            return Status::error(profilePath + ": profile not found");
        }
        return Status::error(profilePath + ": parameter profiles are not supported by this build yet");
    }
    return DetectorFactory([](const std::string& method) { return vision::createDetector(method); });
}

}  // namespace activelight::evaltool
