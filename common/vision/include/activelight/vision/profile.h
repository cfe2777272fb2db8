// Terrain profiles: named parameter sets for one or more detectors, stored as
// JSON or YAML (resources/profiles/), validated against each detector's own
// parameter descriptions so a bad value is reported with its key and range.
#pragma once

#include "activelight/base/status.h"
#include "activelight/vision/params.h"

#include <map>
#include <string>
#include <vector>

namespace activelight::vision {

class Detector;

// File layout (JSON shown; YAML has the same keys):
//   { "format": "activelight-profile", "version": 1,
//     "name": "sand", "description": "...",
//     "detectors": { "camshift": { "segment.method": "hsv", ... }, ... } }
struct Profile {
    std::string name;
    std::string description;
    std::map<std::string, ParamValues> detectors;  // detector name -> values
};

inline constexpr std::size_t kMaxProfileBytes = 1 << 20;

// By extension: .json, .yaml or .yml. Loading checks the layout, that every
// detector exists and every value is valid for it; the errors name the file,
// the detector, the key and the allowed range.
Expected<Profile> loadProfile(const std::string& path);
Status saveProfile(const Profile& profile, const std::string& path);

// Parses profile text ("json" or "yaml"); `origin` prefixes error messages.
Expected<Profile> parseProfile(const std::string& text, const std::string& format,
                               const std::string& origin);
// Serialises to "json" or "yaml".
Expected<std::string> formatProfile(const Profile& profile, const std::string& format);

// Errors of every detector section against the detectors' descriptors.
std::vector<std::string> validateProfile(const Profile& profile);

// Applies the profile's section for `detector` (by its name); a profile with
// no such section changes nothing. All-or-nothing, as Detector::setParams.
std::vector<ParamError> applyProfile(const Profile& profile, Detector& detector);

}  // namespace activelight::vision
