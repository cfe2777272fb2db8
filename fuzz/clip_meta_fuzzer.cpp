// Fuzz harness: a clip's meta.json reader (range-checked keys, the free-form
// scenario object, unknown keys preserved).
//
// Input: the meta.json file's bytes, parsed from memory by parseMeta, the
// parser readMeta runs after its bounded file read (the file reader's own
// checks are unit-tested in tests/media). An accepted file must validate, be
// formatted by formatMeta (what writeMeta writes) and parse again to the same
// values.
#include "fuzz_support.h"

#include "activelight/media/clip.h"

#include <nlohmann/json.hpp>

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace media = activelight::media;
    static const std::string source = "fuzz-input/meta.json";
    static const std::string rewritten = "fuzz-output/meta.json";

    const std::string_view text(reinterpret_cast<const char*>(data), size);
    auto meta = media::parseMeta(text, source);
    if (!meta) {
        ACTIVELIGHT_FUZZ_CHECK(meta.error().find(source) != std::string::npos);
        return 0;
    }
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(media::validateMeta(*meta)));
    auto written = media::formatMeta(*meta, rewritten);
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(written));
    auto again = media::parseMeta(*written, rewritten);
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
    ACTIVELIGHT_FUZZ_CHECK(again->fps == meta->fps && again->width == meta->width &&
                           again->height == meta->height && again->calibrationFrames == meta->calibrationFrames &&
                           again->jpegQuality == meta->jpegQuality && again->colourLevel == meta->colourLevel);
    ACTIVELIGHT_FUZZ_CHECK(nlohmann::json::parse(again->scenarioJson) == nlohmann::json::parse(meta->scenarioJson));
    ACTIVELIGHT_FUZZ_CHECK(nlohmann::json::parse(again->extraJson) == nlohmann::json::parse(meta->extraJson));
    return 0;
}
