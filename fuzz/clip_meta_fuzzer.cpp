// Fuzz harness: a clip's meta.json reader (range-checked keys, the free-form
// scenario object, unknown keys preserved).
//
// Input: the meta.json file's bytes (written to a scratch file in /dev/shm,
// as readMeta reads paths). An accepted file must validate, be written back by
// writeMeta and read again to the same values.
#include "fuzz_support.h"

#include "activelight/media/clip.h"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace media = activelight::media;
    static const activelight::fuzz::ScratchFile input("meta.json");
    static const activelight::fuzz::ScratchFile output("meta-rewritten.json");

    const std::string_view text(reinterpret_cast<const char*>(data), size);
    input.write(text);
    auto meta = media::readMeta(input.path());
    if (!meta) {
        ACTIVELIGHT_FUZZ_CHECK(meta.error().find(input.path()) != std::string::npos);
        return 0;
    }
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(media::validateMeta(*meta)));
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(media::writeMeta(*meta, output.path())));
    auto again = media::readMeta(output.path());
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
    ACTIVELIGHT_FUZZ_CHECK(again->fps == meta->fps && again->width == meta->width &&
                           again->height == meta->height && again->calibrationFrames == meta->calibrationFrames &&
                           again->jpegQuality == meta->jpegQuality && again->colourLevel == meta->colourLevel);
    ACTIVELIGHT_FUZZ_CHECK(nlohmann::json::parse(again->scenarioJson) == nlohmann::json::parse(meta->scenarioJson));
    ACTIVELIGHT_FUZZ_CHECK(nlohmann::json::parse(again->extraJson) == nlohmann::json::parse(meta->extraJson));
    return 0;
}
