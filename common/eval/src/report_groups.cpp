// The table definitions (scenario key per Chapter 5 table) and per-clip facts.
#include "report_groups.h"

#include <cctype>
#include <cmath>
#include <cstdio>

namespace activelight::eval {

namespace {

using nlohmann::json;

std::string numberText(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

std::string valueText(const json& value)
{
    if (value.is_string()) {
        return value.get<std::string>();
    }
    if (value.is_number()) {
        return numberText(value.get<double>());
    }
    return value.dump();
}

std::vector<std::string> shape(const ClipRun&, const ClipFacts& f)
{
    return {f.text("obstacle")};
}

std::vector<std::string> type(const ClipRun&, const ClipFacts& f)
{
    if (f.kind == "none") {
        return {"none"};
    }
    return {f.kind, f.kind + " " + f.text("obstacle")};
}

std::vector<std::string> placement(const ClipRun&, const ClipFacts& f)
{
    return {f.text("placement")};
}

std::vector<std::string> compression(const ClipRun& run, const ClipFacts& f)
{
    // Axis compression c corresponds to JPEG quality 100 - c.
    return {f.text("compression", std::to_string(100 - run.meta.jpegQuality))};
}

std::vector<std::string> colour(const ClipRun& run, const ClipFacts&)
{
    return {std::to_string(run.meta.colourLevel)};
}

std::vector<std::string> fps(const ClipRun& run, const ClipFacts&)
{
    return {numberText(run.meta.fps) + " fps"};
}

std::vector<std::string> resolution(const ClipRun& run, const ClipFacts&)
{
    return {std::to_string(run.meta.width) + "x" + std::to_string(run.meta.height)};
}

std::vector<std::string> speed(const ClipRun&, const ClipFacts& f)
{
    return {f.text("surface") + " " + f.text("speed_kmh") + " km/h"};
}

// Obstacle runs only: the distance tables have nothing to say about clear runs.
std::vector<std::string> obstacleSpeed(const ClipRun&, const ClipFacts& f)
{
    if (f.kind == "none") {
        return {};
    }
    return {f.text("speed_kmh") + " km/h"};
}

std::vector<std::string> obstacleType(const ClipRun& run, const ClipFacts& f)
{
    if (f.kind == "none") {
        return {};
    }
    return type(run, f);
}

std::vector<std::string> lighting(const ClipRun&, const ClipFacts& f)
{
    return {f.text("surface") + " " + f.text("lighting")};
}

std::vector<std::string> surface(const ClipRun&, const ClipFacts& f)
{
    return {f.text("surface") + " " + f.kind};
}

std::vector<std::string> clearConditions(const ClipRun&, const ClipFacts& f)
{
    if (f.kind != "none") {
        return {};
    }
    return {f.text("surface") + " " + f.text("lighting")};
}

}  // namespace

ClipFacts ClipFacts::of(const ClipRun& run)
{
    ClipFacts facts;
    json scenario = json::parse(run.meta.scenarioJson, nullptr, false);
    if (scenario.is_object()) {
        facts.scenario = std::move(scenario);
    }
    std::set<std::string> kinds;
    for (std::size_t i = static_cast<std::size_t>(std::max(run.meta.calibrationFrames, 0)); i < run.labels.size(); ++i) {
        if (run.labels[i].obstacle) {
            kinds.insert(run.labels[i].kind);
        }
    }
    facts.kind = kinds.empty() ? "none" : kinds.size() == 1 ? *kinds.begin() : "mixed";
    const auto tables = facts.scenario.find("tables");
    if (tables != facts.scenario.end() && tables->is_array()) {
        for (const json& entry : *tables) {
            std::string tag = valueText(entry);
            for (char& c : tag) {
                c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            }
            facts.tags.insert(tag);
            std::string digits;
            for (const char c : tag) {
                if (std::isdigit(static_cast<unsigned char>(c)) != 0) {
                    digits += c;
                } else if (!digits.empty()) {
                    break;
                }
            }
            if (!digits.empty()) {
                facts.tags.insert(std::to_string(std::stoi(digits)));
            }
        }
        facts.listsTables = !facts.tags.empty();
    }
    return facts;
}

bool ClipFacts::inTable(const TableSpec& spec) const
{
    if (spec.everyClip || !listsTables || tags.count(spec.key) > 0) {
        return true;
    }
    for (const std::string& number : spec.thesisTables) {
        if (tags.count(number) > 0) {
            return true;
        }
    }
    return false;
}

std::string ClipFacts::text(const char* key, const std::string& fallback) const
{
    const auto it = scenario.find(key);
    return it == scenario.end() || it->is_null() ? fallback : valueText(*it);
}

bool NaturalLess::operator()(const std::string& a, const std::string& b) const
{
    std::size_t i = 0;
    std::size_t j = 0;
    while (i < a.size() && j < b.size()) {
        const bool digitA = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
        const bool digitB = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
        if (digitA && digitB) {
            std::size_t endA = i;
            std::size_t endB = j;
            while (endA < a.size() && (std::isdigit(static_cast<unsigned char>(a[endA])) != 0 || a[endA] == '.')) {
                ++endA;
            }
            while (endB < b.size() && (std::isdigit(static_cast<unsigned char>(b[endB])) != 0 || b[endB] == '.')) {
                ++endB;
            }
            const double numberA = std::atof(a.substr(i, endA - i).c_str());
            const double numberB = std::atof(b.substr(j, endB - j).c_str());
            if (numberA != numberB) {
                return numberA < numberB;
            }
            i = endA;
            j = endB;
            continue;
        }
        if (a[i] != b[j]) {
            return a[i] < b[j];
        }
        ++i;
        ++j;
    }
    if ((a.size() - i) != (b.size() - j)) {
        return a.size() - i < b.size() - j;
    }
    return a < b;  // equal up to number spelling ("5" vs "5.0"): any strict order
}

const std::vector<TableSpec>& detectionTables()
{
    static const std::vector<TableSpec> kTables = {
        {"shape", "Detection ratio by obstacle shape (thesis Table 5)", {"5"}, &shape},
        {"type", "Detection ratio by obstacle type (thesis Table 6)", {"6"}, &type},
        {"placement", "Detection ratio by placement w.r.t. the pattern (thesis Table 7)", {"7"}, &placement},
        {"compression", "Detection ratio by image compression, Axis % (thesis Table 8)", {"8"}, &compression},
        {"colour", "Detection ratio by colour level, % (thesis Table 9)", {"9"}, &colour},
        {"resolution", "Detection ratio by resolution (series of thesis Table 10)", {"10"}, &resolution},
        {"fps", "Detection ratio by frame rate (series of thesis Table 11)", {"11"}, &fps},
        {"speed", "Detection ratio by surface and rover speed (thesis Tables 13, 15)", {"13", "15"}, &speed},
        {"lighting", "Detection ratio by lighting (thesis Table 14)", {"14"}, &lighting},
        {"surface", "Detection ratio by surface and obstacle kind (thesis Table 16)", {"16"}, &surface},
        // Not in the thesis: false alarms on runs without any obstacle.
        {"clear", "Obstacle-free runs by surface and lighting (false alarms only)", {}, &clearConditions},
    };
    return kTables;
}

const std::vector<TableSpec>& latencyTables()
{
    static const std::vector<TableSpec> kTables = {
        {"resolution", "Detection time by resolution, ms median / p99 (thesis Table 10)", {"10"}, &resolution},
        {"fps", "Detection time by frame rate, ms median / p99 (thesis Table 11)", {"11"}, &fps},
        {"compression", "Detection time by image compression, ms median / p99 (thesis Table 12)", {"12"},
         &compression},
    };
    return kTables;
}

const std::vector<TableSpec>& flagDistanceTables()
{
    static const std::vector<TableSpec> kTables = {
        {"speed_kmh",
         "Distance ahead of the rover front at the first flagged obstacle frame, m, min / median (hits), by speed",
         {},
         &obstacleSpeed,
         true},
    };
    return kTables;
}

const std::vector<TableSpec>& firstFlagErrorTables()
{
    static const std::vector<TableSpec> kTables = {
        {"type",
         "Distance estimate error |detector - label| at the first flagged obstacle frame, m, median / p90 (hits), by "
         "obstacle type",
         {},
         &obstacleType,
         true},
    };
    return kTables;
}

const std::vector<TableSpec>& distanceErrorTables()
{
    static const std::vector<TableSpec> kTables = {
        {"type",
         "Distance estimate error |detector - label|, m, median / p90 (every flagged obstacle frame), by obstacle type",
         {},
         &obstacleType,
         true},
    };
    return kTables;
}

}  // namespace activelight::eval
