// Detector creation for activelight-eval: the vision registry plus profile parameters.
#include "detector_setup.h"

#include "activelight/vision/profile.h"

#include <memory>

namespace activelight::evaltool {

Expected<DetectorFactory> makeDetectorFactory(const std::string& profilePath)
{
    if (profilePath.empty()) {
        return DetectorFactory([](const std::string& method) { return vision::createDetector(method); });
    }
    // loadProfile validates every section against its detector's parameter
    // descriptions, so a bad value is reported once, before any clip runs.
    auto loaded = vision::loadProfile(profilePath);
    if (!loaded) {
        return loaded.status();
    }
    auto profile = std::make_shared<const vision::Profile>(std::move(*loaded));
    return DetectorFactory(
        [profile, profilePath](const std::string& method) -> Expected<std::unique_ptr<vision::Detector>> {
            auto detector = vision::createDetector(method);
            if (!detector) {
                return detector.status();
            }
            const std::vector<vision::ParamError> errors = vision::applyProfile(*profile, **detector);
            if (!errors.empty()) {
                return Status::error(profilePath + ": " + method + ": " + errors.front().name + ": " +
                                     errors.front().message);
            }
            return detector;
        });
}

}  // namespace activelight::evaltool
