// meta.json: reading with range checks, writing with unknown keys preserved.
#include "activelight/media/clip.h"

#include "file_util.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>

namespace activelight::media {

namespace {

using nlohmann::json;

struct IntRange {
    const char* key;
    int ClipMeta::*field;
    int low;
    int high;
    bool required;
};

constexpr IntRange kIntKeys[] = {
    {"width", &ClipMeta::width, 8, 8192, true},
    {"height", &ClipMeta::height, 8, 8192, true},
    {"calibration_frames", &ClipMeta::calibrationFrames, 0, 1000000, true},
    {"jpeg_quality", &ClipMeta::jpegQuality, 1, 100, false},
    {"colour_level", &ClipMeta::colourLevel, 0, 100, false},
};

constexpr double kMaxFps = 120.0;

std::string rangeText(int low, int high)
{
    return "an integer in [" + std::to_string(low) + ", " + std::to_string(high) + "]";
}

Status readIntKey(const json& object, const IntRange& range, ClipMeta& meta, const std::string& path)
{
    const auto it = object.find(range.key);
    if (it == object.end()) {
        return range.required ? Status::error(path + ": missing key \"" + range.key + "\" (" +
                                              rangeText(range.low, range.high) + ")")
                              : Status::ok();
    }
    const bool integral = it->is_number_integer() ||
                          (it->is_number_float() && std::nearbyint(it->get<double>()) == it->get<double>());
    const double value = it->is_number() ? it->get<double>() : NAN;
    if (!integral || !(value >= range.low && value <= range.high)) {
        return Status::error(path + ": key \"" + range.key + "\" is " + it->dump() + ", expected " +
                             rangeText(range.low, range.high));
    }
    meta.*range.field = static_cast<int>(value);
    return Status::ok();
}

Status metaFromJson(const json& root, ClipMeta& meta, const std::string& path)
{
    if (!root.is_object()) {
        return Status::error(path + ": top level is not a JSON object");
    }
    const auto fps = root.find("fps");
    if (fps == root.end()) {
        return Status::error(path + ": missing key \"fps\" (a number in (0, 120])");
    }
    if (!fps->is_number() || !(fps->get<double>() > 0.0 && fps->get<double>() <= kMaxFps)) {
        return Status::error(path + ": key \"fps\" is " + fps->dump() + ", expected a number in (0, 120]");
    }
    meta.fps = fps->get<double>();
    for (const IntRange& range : kIntKeys) {
        if (Status status = readIntKey(root, range, meta, path); !status) {
            return status;
        }
    }
    json extra = json::object();
    meta.scenarioJson = "{}";
    for (const auto& [key, value] : root.items()) {
        if (key == "scenario") {
            if (!value.is_object()) {
                return Status::error(path + ": key \"scenario\" is " + value.dump() +
                                     ", expected a JSON object");
            }
            meta.scenarioJson = value.dump();
        } else if (key != "fps" && std::none_of(std::begin(kIntKeys), std::end(kIntKeys),
                                                [&](const IntRange& r) { return key == r.key; })) {
            extra[key] = value;
        }
    }
    meta.extraJson = extra.dump();
    return Status::ok();
}

}  // namespace

Status validateMeta(const ClipMeta& meta)
{
    if (!(meta.fps > 0.0 && meta.fps <= kMaxFps)) {
        return Status::error("meta.json key \"fps\" is " + std::to_string(meta.fps) +
                             ", expected a number in (0, 120]");
    }
    for (const IntRange& range : kIntKeys) {
        const int value = meta.*range.field;
        if (value < range.low || value > range.high) {
            return Status::error("meta.json key \"" + std::string(range.key) + "\" is " +
                                 std::to_string(value) + ", expected " + rangeText(range.low, range.high));
        }
    }
    const json scenario = json::parse(meta.scenarioJson, nullptr, false);
    if (scenario.is_discarded() || !scenario.is_object()) {
        return Status::error("meta.json key \"scenario\" must be a JSON object");
    }
    const json extra = json::parse(meta.extraJson, nullptr, false);
    if (extra.is_discarded() || !extra.is_object()) {
        return Status::error("meta.json extra keys must form a JSON object");
    }
    return Status::ok();
}

Expected<ClipMeta> readMeta(const std::string& metaJsonPath)
{
    auto text = readBoundedFile(metaJsonPath, kMaxMetaJsonBytes);
    if (!text) {
        return text.status();
    }
    return parseMeta(*text, metaJsonPath);
}

Expected<ClipMeta> parseMeta(std::string_view text, const std::string& metaJsonPath)
{
    if (text.size() > kMaxMetaJsonBytes) {
        return Status::error(metaJsonPath + ": text is " + std::to_string(text.size()) + " bytes, more than the " +
                             std::to_string(kMaxMetaJsonBytes) + " allowed");
    }
    json root;
    // Copying and serialising nested values recurses, so depth is bounded
    // while parsing, before any copy is made.
    bool tooDeep = false;
    const json::parser_callback_t limitDepth = [&tooDeep](int depth, json::parse_event_t, json&) {
        if (depth > kMaxMetaJsonDepth) {
            tooDeep = true;
            return false;
        }
        return true;
    };
    try {
        root = json::parse(text, limitDepth);
    } catch (const json::exception& error) {
        // nlohmann reports the byte offset and what it expected, or a number
        // that does not fit a double.
        return Status::error(metaJsonPath + ": malformed JSON: " + error.what());
    }
    if (tooDeep) {
        return Status::error(metaJsonPath + ": JSON nested deeper than " +
                             std::to_string(kMaxMetaJsonDepth) + " levels");
    }
    ClipMeta meta;
    if (Status status = metaFromJson(root, meta, metaJsonPath); !status) {
        return status;
    }
    return meta;
}

Status writeMeta(const ClipMeta& meta, const std::string& metaJsonPath)
{
    auto text = formatMeta(meta, metaJsonPath);
    if (!text) {
        return text.status();
    }
    return writeFileAtomically(metaJsonPath, *text);
}

Expected<std::string> formatMeta(const ClipMeta& meta, const std::string& metaJsonPath)
{
    if (Status status = validateMeta(meta); !status) {
        return Status::error(metaJsonPath + ": " + status.message());
    }
    json root = json::parse(meta.extraJson);
    // Integral frame rates are written as integers, as the format shows them.
    if (std::nearbyint(meta.fps) == meta.fps) {
        root["fps"] = static_cast<int>(meta.fps);
    } else {
        root["fps"] = meta.fps;
    }
    for (const IntRange& range : kIntKeys) {
        root[range.key] = meta.*range.field;
    }
    root["scenario"] = json::parse(meta.scenarioJson);
    return root.dump(2) + "\n";
}

}  // namespace activelight::media
