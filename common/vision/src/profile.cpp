// Terrain profile files: JSON (nlohmann) and YAML (yaml-cpp) parsing, writing
// and validation against the detectors' parameter descriptors.
#include "activelight/vision/profile.h"

#include "activelight/base/utf8.h"
#include "activelight/vision/detector.h"

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <utility>

namespace activelight::vision {

namespace {

constexpr const char* kFormat = "activelight-profile";

std::string formatOf(const std::string& path)
{
    const auto dot = path.find_last_of('.');
    const std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
    if (ext == "json") {
        return "json";
    }
    if (ext == "yaml" || ext == "yml") {
        return "yaml";
    }
    return {};
}

Expected<ParamValue> fromJson(const nlohmann::json& v, const std::string& where)
{
    if (v.is_boolean()) {
        return ParamValue{v.get<bool>()};
    }
    if (v.is_number_integer()) {
        return ParamValue{v.get<std::int64_t>()};
    }
    if (v.is_number()) {
        return ParamValue{v.get<double>()};
    }
    if (v.is_string()) {
        return ParamValue{v.get<std::string>()};
    }
    return Status::error(where + ": must be a number, true/false or a string");
}

// YAML scalars are untyped: true/false, then an integer, then a number,
// else a string.
ParamValue fromYamlScalar(const std::string& text)
{
    if (text == "true" || text == "false") {
        return ParamValue{text == "true"};
    }
    std::int64_t i = 0;
    const char* end = text.data() + text.size();
    if (auto [p, ec] = std::from_chars(text.data(), end, i); ec == std::errc() && p == end) {
        return ParamValue{i};
    }
    char* stop = nullptr;
    const double d = std::strtod(text.c_str(), &stop);
    if (!text.empty() && stop == text.c_str() + text.size()) {
        return ParamValue{d};
    }
    return ParamValue{text};
}

// Profile names and descriptions are shown by the console and written back
// as JSON, which must be UTF-8: well-formed UTF-8 without control characters
// (a description may have line breaks and tabs).
bool isProfileText(const std::string& text, bool multiLine)
{
    return isUtf8Text(text, TextPolicy{.allowControls = false, .allowLineBreaks = multiLine});
}

// An optional text key: absent reads as "", any other type is an error
// (json::value() would throw instead).
Expected<std::string> jsonText(const nlohmann::json& doc, const char* key, const std::string& origin)
{
    const auto it = doc.find(key);
    if (it == doc.end()) {
        return std::string();
    }
    if (!it->is_string()) {
        return Status::error(origin + ": key '" + key + "' must be a string");
    }
    return it->get<std::string>();
}

Expected<Profile> fromJsonText(const std::string& text, const std::string& origin)
{
    const auto doc = nlohmann::json::parse(text, nullptr, false);
    if (doc.is_discarded() || !doc.is_object()) {
        return Status::error(origin + ": not a JSON object");
    }
    const auto format = jsonText(doc, "format", origin);
    if (!format || *format != kFormat) {
        return Status::error(origin + ": key 'format' must be \"" + std::string(kFormat) + "\"");
    }
    if (!doc.contains("version") || !doc["version"].is_number_integer() || doc["version"] != 1) {
        return Status::error(origin + ": key 'version' must be 1");
    }
    Profile p;
    for (auto [key, field] : {std::pair{"name", &p.name}, std::pair{"description", &p.description}}) {
        auto value = jsonText(doc, key, origin);
        if (!value) {
            return value.status();
        }
        *field = std::move(*value);
    }
    if (!doc.contains("detectors") || !doc["detectors"].is_object()) {
        return Status::error(origin + ": key 'detectors' must map detector names to parameters");
    }
    for (const auto& [det, values] : doc["detectors"].items()) {
        if (!values.is_object()) {
            return Status::error(origin + ": 'detectors." + det + "' must map keys to values");
        }
        auto& out = p.detectors[det];
        for (const auto& [key, v] : values.items()) {
            auto value = fromJson(v, origin + ": 'detectors." + det + "." + key + "'");
            if (!value) {
                return value.status();
            }
            out[key] = *value;
        }
    }
    return p;
}

Expected<Profile> fromYamlText(const std::string& text, const std::string& origin)
{
    try {
        const YAML::Node doc = YAML::Load(text);
        if (!doc.IsMap()) {
            return Status::error(origin + ": not a YAML mapping");
        }
        if (!doc["format"] || doc["format"].as<std::string>() != kFormat) {
            return Status::error(origin + ": key 'format' must be \"" + std::string(kFormat) + "\"");
        }
        if (!doc["version"] || doc["version"].as<std::string>() != "1") {
            return Status::error(origin + ": key 'version' must be 1");
        }
        Profile p;
        p.name = doc["name"] ? doc["name"].as<std::string>() : "";
        p.description = doc["description"] ? doc["description"].as<std::string>() : "";
        const YAML::Node dets = doc["detectors"];
        if (!dets || !dets.IsMap()) {
            return Status::error(origin + ": key 'detectors' must map detector names to parameters");
        }
        for (const auto& d : dets) {
            const auto det = d.first.as<std::string>();
            if (!d.second.IsMap()) {
                return Status::error(origin + ": 'detectors." + det + "' must map keys to values");
            }
            auto& out = p.detectors[det];
            for (const auto& kv : d.second) {
                const auto key = kv.first.as<std::string>();
                if (!kv.second.IsScalar()) {
                    return Status::error(origin + ": 'detectors." + det + "." + key +
                                         "' must be a number, true/false or a string");
                }
                out[key] = fromYamlScalar(kv.second.as<std::string>());
            }
        }
        return p;
    } catch (const std::exception& e) {
        return Status::error(origin + ": " + e.what());
    }
}

nlohmann::json toJson(const ParamValue& v)
{
    if (const auto* b = std::get_if<bool>(&v)) {
        return *b;
    }
    if (const auto* i = std::get_if<std::int64_t>(&v)) {
        return *i;
    }
    if (const auto* d = std::get_if<double>(&v)) {
        return *d;
    }
    return std::get<std::string>(v);
}

void emitYaml(YAML::Emitter& out, const ParamValue& v)
{
    if (const auto* b = std::get_if<bool>(&v)) {
        out << (*b ? "true" : "false");
    } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
        out << *i;
    } else if (const auto* d = std::get_if<double>(&v)) {
        std::ostringstream s;
        s.precision(17);
        s << *d;
        // Keep a decimal point so the value reads back as a number, not an integer.
        std::string t = s.str();
        if (t.find_first_of(".eE") == std::string::npos) {
            t += ".0";
        }
        out << t;
    } else {
        out << YAML::DoubleQuoted << std::get<std::string>(v);
    }
}

}  // namespace

Expected<Profile> parseProfile(const std::string& text, const std::string& format,
                               const std::string& origin)
{
    auto parsed = format == "json"   ? fromJsonText(text, origin)
                  : format == "yaml" ? fromYamlText(text, origin)
                                     : Expected<Profile>(Status::error(
                                           origin + ": profile format must be json or yaml"));
    if (!parsed) {
        return parsed;
    }
    if (!isProfileText(parsed->name, false)) {
        return Status::error(origin + ": key 'name' must be UTF-8 text without control characters");
    }
    if (!isProfileText(parsed->description, true)) {
        return Status::error(origin +
                             ": key 'description' must be UTF-8 text without control characters "
                             "other than line breaks and tabs");
    }
    if (auto errors = validateProfile(*parsed); !errors.empty()) {
        std::string all;
        for (const auto& e : errors) {
            all += (all.empty() ? "" : "; ") + origin + ": " + e;
        }
        return Status::error(all);
    }
    return parsed;
}

Expected<std::string> formatProfile(const Profile& profile, const std::string& format)
{
    if (format == "json") {
        nlohmann::json doc;
        doc["format"] = kFormat;
        doc["version"] = 1;
        doc["name"] = profile.name;
        doc["description"] = profile.description;
        doc["detectors"] = nlohmann::json::object();
        for (const auto& [det, values] : profile.detectors) {
            auto& section = doc["detectors"][det];
            section = nlohmann::json::object();
            for (const auto& [key, v] : values) {
                section[key] = toJson(v);
            }
        }
        try {
            return doc.dump(2) + "\n";
        } catch (const nlohmann::json::exception& e) {  // text that is not UTF-8
            return Status::error(std::string("profile cannot be written as JSON: ") + e.what());
        }
    }
    if (format == "yaml") {
        YAML::Emitter out;
        out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << kFormat;
        out << YAML::Key << "version" << YAML::Value << 1;
        out << YAML::Key << "name" << YAML::Value << profile.name;
        out << YAML::Key << "description" << YAML::Value << profile.description;
        out << YAML::Key << "detectors" << YAML::Value << YAML::BeginMap;
        for (const auto& [det, values] : profile.detectors) {
            out << YAML::Key << det << YAML::Value << YAML::BeginMap;
            for (const auto& [key, v] : values) {
                out << YAML::Key << key << YAML::Value;
                emitYaml(out, v);
            }
            out << YAML::EndMap;
        }
        out << YAML::EndMap << YAML::EndMap;
        return std::string(out.c_str()) + "\n";
    }
    return Status::error("profile format must be json or yaml, not '" + format + "'");
}

std::vector<std::string> validateProfile(const Profile& profile)
{
    std::vector<std::string> errors;
    for (const auto& [det, values] : profile.detectors) {
        auto created = createDetector(det);
        if (!created) {
            errors.push_back("'detectors." + det + "': " + created.error());
            continue;
        }
        for (const auto& e : validateParams((*created)->describeParams(), values)) {
            errors.push_back(det + ": " + e.message);
        }
    }
    return errors;
}

std::vector<ParamError> applyProfile(const Profile& profile, Detector& detector)
{
    const auto it = profile.detectors.find(detector.name());
    if (it == profile.detectors.end()) {
        return {};
    }
    return detector.setParams(it->second);
}

Expected<Profile> loadProfile(const std::string& path)
{
    const std::string format = formatOf(path);
    if (format.empty()) {
        return Status::error(path + ": a profile must end in .json, .yaml or .yml");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Status::error(path + ": cannot open profile");
    }
    std::string text(kMaxProfileBytes + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxProfileBytes) {
        return Status::error(path + ": profile larger than " + std::to_string(kMaxProfileBytes) +
                             " bytes");
    }
    return parseProfile(text, format, path);
}

Status saveProfile(const Profile& profile, const std::string& path)
{
    const std::string format = formatOf(path);
    if (format.empty()) {
        return Status::error(path + ": a profile must end in .json, .yaml or .yml");
    }
    auto text = formatProfile(profile, format);
    if (!text) {
        return text.status();
    }
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << *text;
    out.close();
    if (!out) {
        return Status::error(path + ": cannot write profile");
    }
    return Status::ok();
}

}  // namespace activelight::vision
