// Internal: which scenario key each Chapter 5 table groups by, and the facts
// about a clip (scenario, obstacle kind, table membership) the grouping reads.
#pragma once

#include "activelight/eval/report.h"

#include <nlohmann/json.hpp>

#include <set>
#include <string>
#include <vector>

namespace activelight::eval {

struct ClipFacts;

struct TableSpec {
    const char* key;
    const char* title;
    std::vector<std::string> thesisTables;  // numbers of the thesis tables it reproduces
    // The group(s) the clip falls in; none leaves it out of the table.
    std::vector<std::string> (*values)(const ClipRun& run, const ClipFacts& facts);
    // Counts every clip whatever tables its scenario lists (tables that are
    // not one of the thesis' series).
    bool everyClip = false;
};

struct ClipFacts {
    nlohmann::json scenario = nlohmann::json::object();
    std::string kind = "none";   // positive | negative | mixed | none, from the labels
    bool listsTables = false;    // the scenario has a non-empty "tables" list
    std::set<std::string> tags;  // its entries lower-cased, plus the numbers in them

    static ClipFacts of(const ClipRun& run);
    bool inTable(const TableSpec& spec) const;
    // The scenario's value for `key` as text, or `fallback`.
    std::string text(const char* key, const std::string& fallback = "unspecified") const;
};

// Orders "5 km/h" before "10 km/h": digit runs compare as numbers.
struct NaturalLess {
    bool operator()(const std::string& a, const std::string& b) const;
};

const std::vector<TableSpec>& detectionTables();
const std::vector<TableSpec>& latencyTables();
const std::vector<TableSpec>& flagDistanceTables();
const std::vector<TableSpec>& firstFlagErrorTables();
const std::vector<TableSpec>& distanceErrorTables();

}  // namespace activelight::eval
