// Self-describing, validated parameters: every tunable of a segmenter or
// detector is described (name, range, unit) so the console and profile files
// can set it without linking vision code.
#pragma once

#include "activelight/base/status.h"

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace activelight::vision {

enum class ParamType { Double, Int, Bool, Enum };

// A parameter's value. Enum parameters hold their choice as a string.
using ParamValue = std::variant<double, std::int64_t, bool, std::string>;

struct ParamDescriptor {
    std::string name;     // dotted key, unique within a detector, e.g. "hsv.hue_low"
    std::string group;    // UI group, e.g. "Segmentation"
    std::string label;    // human-readable name
    ParamType type = ParamType::Double;
    double min = 0.0;     // inclusive, numbers only
    double max = 0.0;     // inclusive, numbers only
    double step = 1.0;    // UI step, numbers only
    std::string unit;     // "px", "deg", "" ...
    ParamValue defaultValue = 0.0;
    std::vector<std::string> choices;  // Enum only
    std::string help;
};

// name -> value, as loaded from a profile or received from the console.
using ParamValues = std::map<std::string, ParamValue>;

// Checks one value against its descriptor; numbers are converted between
// int and double where the value is exact. Returns the normalised value or a
// message naming the key and the allowed range.
Expected<ParamValue> validateParam(const ParamDescriptor& descriptor, const ParamValue& value);

// Validates every entry of `values` against `descriptors` (unknown names are
// errors) and returns all errors, one per bad key; empty when all are valid.
struct ParamError {
    std::string name;
    std::string message;
};
std::vector<ParamError> validateParams(const std::vector<ParamDescriptor>& descriptors,
                                       const ParamValues& values);

// Helpers for reading a validated value of a known type.
double asDouble(const ParamValue& value);
std::int64_t asInt(const ParamValue& value);
bool asBool(const ParamValue& value);
const std::string& asString(const ParamValue& value);

// The defaults of a set of descriptors.
ParamValues defaultValues(const std::vector<ParamDescriptor>& descriptors);

}  // namespace activelight::vision
