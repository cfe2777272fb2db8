// Internal: binds ParamDescriptors to the fields of a Params struct, so each
// detector declares a parameter once (name, range, unit, field) and gets
// describe / read / validated all-or-nothing write for free.
#pragma once

#include "activelight/vision/params.h"

#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace activelight::vision::detail {

template <typename P>
class ParamTable {
public:
    // Cross-field rules (e.g. low < high) run after the per-key range checks.
    using Check = std::function<std::vector<ParamError>(const P&)>;

    // `field` maps a Params object to the member the descriptor controls;
    // its type decides the conversion (double, int, bool, std::string).
    template <typename Field>
    ParamTable& add(ParamDescriptor descriptor, Field field)
    {
        Entry entry;
        entry.descriptor = std::move(descriptor);
        entry.get = [field](const P& p) -> ParamValue {
            const auto& member = field(const_cast<P&>(p));
            return toValue(member);
        };
        entry.set = [field](P& p, const ParamValue& v) { fromValue(field(p), v); };
        entries_.push_back(std::move(entry));
        return *this;
    }

    ParamTable& check(Check rule)
    {
        checks_.push_back(std::move(rule));
        return *this;
    }

    // Descriptors with the defaults of a value-initialised P.
    std::vector<ParamDescriptor> describe() const
    {
        std::vector<ParamDescriptor> out;
        out.reserve(entries_.size());
        for (const auto& e : entries_) {
            out.push_back(e.descriptor);
            out.back().defaultValue = e.get(P{});
        }
        return out;
    }

    ParamValues values(const P& p) const
    {
        ParamValues out;
        for (const auto& e : entries_) {
            out[e.descriptor.name] = e.get(p);
        }
        return out;
    }

    // Validates every value, then the cross-field rules on the result; writes
    // `p` only when everything is valid.
    std::vector<ParamError> apply(P& p, const ParamValues& values) const
    {
        std::vector<ParamError> errors;
        P next = p;
        for (const auto& [name, value] : values) {
            const Entry* entry = find(name);
            if (entry == nullptr) {
                errors.push_back({name, "'" + name + "' is not a parameter of this detector"});
                continue;
            }
            auto checked = validateParam(entry->descriptor, value);
            if (!checked) {
                errors.push_back({name, checked.error()});
                continue;
            }
            entry->set(next, *checked);
        }
        if (!errors.empty()) {
            return errors;
        }
        for (const auto& rule : checks_) {
            auto more = rule(next);
            errors.insert(errors.end(), more.begin(), more.end());
        }
        if (errors.empty()) {
            p = std::move(next);
        }
        return errors;
    }

private:
    struct Entry {
        ParamDescriptor descriptor;
        std::function<ParamValue(const P&)> get;
        std::function<void(P&, const ParamValue&)> set;
    };

    const Entry* find(const std::string& name) const
    {
        for (const auto& e : entries_) {
            if (e.descriptor.name == name) {
                return &e;
            }
        }
        return nullptr;
    }

    template <typename T>
    static ParamValue toValue(const T& member)
    {
        if constexpr (std::is_same_v<T, bool>) {
            return ParamValue{member};
        } else if constexpr (std::is_integral_v<T>) {
            return ParamValue{static_cast<std::int64_t>(member)};
        } else if constexpr (std::is_floating_point_v<T>) {
            return ParamValue{static_cast<double>(member)};
        } else {
            return ParamValue{std::string(member)};
        }
    }

    template <typename T>
    static void fromValue(T& member, const ParamValue& v)
    {
        if constexpr (std::is_same_v<T, bool>) {
            member = asBool(v);
        } else if constexpr (std::is_integral_v<T>) {
            member = static_cast<T>(asInt(v));
        } else if constexpr (std::is_floating_point_v<T>) {
            member = static_cast<T>(asDouble(v));
        } else {
            member = asString(v);
        }
    }

    std::vector<Entry> entries_;
    std::vector<Check> checks_;
};

// Shorthand for building descriptors in tables.
inline ParamDescriptor number(std::string name, std::string group, std::string label, double min,
                              double max, double step, std::string unit, std::string help)
{
    ParamDescriptor d;
    d.name = std::move(name);
    d.group = std::move(group);
    d.label = std::move(label);
    d.type = ParamType::Double;
    d.min = min;
    d.max = max;
    d.step = step;
    d.unit = std::move(unit);
    d.help = std::move(help);
    return d;
}

inline ParamDescriptor integer(std::string name, std::string group, std::string label, int min,
                               int max, std::string unit, std::string help)
{
    ParamDescriptor d = number(std::move(name), std::move(group), std::move(label), min, max, 1.0,
                               std::move(unit), std::move(help));
    d.type = ParamType::Int;
    return d;
}

inline ParamDescriptor flag(std::string name, std::string group, std::string label,
                            std::string help)
{
    ParamDescriptor d;
    d.name = std::move(name);
    d.group = std::move(group);
    d.label = std::move(label);
    d.type = ParamType::Bool;
    d.help = std::move(help);
    return d;
}

inline ParamDescriptor choice(std::string name, std::string group, std::string label,
                              std::vector<std::string> choices, std::string help)
{
    ParamDescriptor d;
    d.name = std::move(name);
    d.group = std::move(group);
    d.label = std::move(label);
    d.type = ParamType::Enum;
    d.choices = std::move(choices);
    d.help = std::move(help);
    return d;
}

}  // namespace activelight::vision::detail
