// Validation and conversion of self-describing parameters.
#include "activelight/vision/params.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace activelight::vision {

namespace {

std::string rangeText(const ParamDescriptor& d)
{
    std::ostringstream out;
    out << "[" << d.min << ", " << d.max << "]";
    if (!d.unit.empty()) {
        out << " " << d.unit;
    }
    return out.str();
}

std::optional<double> numeric(const ParamValue& value)
{
    if (const auto* d = std::get_if<double>(&value)) {
        return *d;
    }
    if (const auto* i = std::get_if<std::int64_t>(&value)) {
        return static_cast<double>(*i);
    }
    return std::nullopt;
}

}  // namespace

Expected<ParamValue> validateParam(const ParamDescriptor& d, const ParamValue& value)
{
    const std::string prefix = "'" + d.name + "' ";
    switch (d.type) {
    case ParamType::Bool:
        if (const auto* b = std::get_if<bool>(&value)) {
            return ParamValue{*b};
        }
        return Status::error(prefix + "must be true or false");
    case ParamType::Enum: {
        const auto* s = std::get_if<std::string>(&value);
        if (s != nullptr && std::find(d.choices.begin(), d.choices.end(), *s) != d.choices.end()) {
            return ParamValue{*s};
        }
        std::string list;
        for (const auto& c : d.choices) {
            list += (list.empty() ? "" : ", ") + c;
        }
        return Status::error(prefix + "must be one of: " + list);
    }
    case ParamType::Int: {
        const auto n = numeric(value);
        if (!n || !std::isfinite(*n) || std::floor(*n) != *n) {
            return Status::error(prefix + "must be an integer in " + rangeText(d));
        }
        if (*n < d.min || *n > d.max) {
            return Status::error(prefix + "must be in " + rangeText(d));
        }
        return ParamValue{static_cast<std::int64_t>(*n)};
    }
    case ParamType::Double: {
        const auto n = numeric(value);
        if (!n || !std::isfinite(*n)) {
            return Status::error(prefix + "must be a number in " + rangeText(d));
        }
        if (*n < d.min || *n > d.max) {
            return Status::error(prefix + "must be in " + rangeText(d));
        }
        return ParamValue{*n};
    }
    }
    return Status::error(prefix + "has an unknown type");
}

std::vector<ParamError> validateParams(const std::vector<ParamDescriptor>& descriptors,
                                       const ParamValues& values)
{
    std::vector<ParamError> errors;
    for (const auto& [name, value] : values) {
        const auto it = std::find_if(descriptors.begin(), descriptors.end(),
                                     [&](const ParamDescriptor& d) { return d.name == name; });
        if (it == descriptors.end()) {
            errors.push_back({name, "'" + name + "' is not a parameter of this detector"});
            continue;
        }
        if (auto checked = validateParam(*it, value); !checked) {
            errors.push_back({name, checked.error()});
        }
    }
    return errors;
}

double asDouble(const ParamValue& value)
{
    return numeric(value).value_or(0.0);
}

std::int64_t asInt(const ParamValue& value)
{
    return static_cast<std::int64_t>(std::llround(numeric(value).value_or(0.0)));
}

bool asBool(const ParamValue& value)
{
    const auto* b = std::get_if<bool>(&value);
    return b != nullptr && *b;
}

const std::string& asString(const ParamValue& value)
{
    static const std::string empty;
    const auto* s = std::get_if<std::string>(&value);
    return s != nullptr ? *s : empty;
}

ParamValues defaultValues(const std::vector<ParamDescriptor>& descriptors)
{
    ParamValues values;
    for (const auto& d : descriptors) {
        values[d.name] = d.defaultValue;
    }
    return values;
}

}  // namespace activelight::vision
