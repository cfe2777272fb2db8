// Fuzz harness: the vision library's terrain profile parser (JSON and YAML,
// validated against every named detector's parameter descriptors).
//
// Input: a profile file's text, parsed both as JSON and as YAML (so corpus
// files are plain profiles of either format). A rejection must name the file;
// an accepted profile must validate, and must serialise to JSON and to YAML
// (the console saves profiles in either format) into text that parses again
// to the same profile.
#include "fuzz_support.h"

#include "activelight/vision/profile.h"

#include <string>

namespace {

namespace vision = activelight::vision;

bool sameProfile(const vision::Profile& a, const vision::Profile& b)
{
    return a.name == b.name && a.description == b.description && a.detectors == b.detectors;
}

void checkOne(const std::string& text, const std::string& format)
{
    const std::string origin = "fuzz." + format;
    auto profile = vision::parseProfile(text, format, origin);
    if (!profile) {
        ACTIVELIGHT_FUZZ_CHECK(profile.error().find(origin) != std::string::npos);
        return;
    }
    ACTIVELIGHT_FUZZ_CHECK(vision::validateProfile(*profile).empty());
    for (const std::string out : {"json", "yaml"}) {
        auto written = vision::formatProfile(*profile, out);
        ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(written));
        auto again = vision::parseProfile(*written, out, "roundtrip." + out);
        ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
        ACTIVELIGHT_FUZZ_CHECK(sameProfile(*again, *profile));
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    // loadProfile reads at most kMaxProfileBytes before parsing.
    if (size > vision::kMaxProfileBytes) {
        return 0;
    }
    const std::string text(reinterpret_cast<const char*>(data), size);
    checkOne(text, "json");
    checkOne(text, "yaml");
    return 0;
}
