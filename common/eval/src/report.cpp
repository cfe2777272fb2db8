// Grouping of clip scores into the Chapter 5 tables, and their text and JSON forms.
#include "activelight/eval/report.h"

#include "report_groups.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>

namespace activelight::eval {

namespace {

using nlohmann::json;

void addScore(GroupCell& cell, const ClipScore& score)
{
    cell.attempts += score.attempt ? 1 : 0;
    cell.hits += score.hit ? 1 : 0;
    cell.scoredClearFrames += score.scoredClearFrames;
    cell.falseAlarmFrames += score.falseAlarmFrames;
    cell.calibrationFailures += score.calibrated ? 0 : 1;
}

std::vector<double> latencySamples(const std::vector<ClipRun>& runs, const std::vector<std::size_t>& clips,
                                   std::size_t method)
{
    std::vector<double> ms;
    for (const std::size_t clip : clips) {
        for (const FrameOutcome& frame : runs[clip].outcomes[method]) {
            if (frame.ready) {
                ms.push_back(frame.ms);
            }
        }
    }
    return ms;
}

// One distance of ClipScore (`member`) from every hit of the clips that has it.
std::vector<double> hitSamples(const std::vector<std::vector<ClipScore>>& scores, const std::vector<std::size_t>& clips,
                               std::size_t method, std::optional<double> ClipScore::*member)
{
    std::vector<double> metres;
    for (const std::size_t clip : clips) {
        const ClipScore& score = scores[clip][method];
        if (score.hit && score.*member) {
            metres.push_back(*(score.*member));
        }
    }
    return metres;
}

std::vector<double> errorSamples(const std::vector<std::vector<std::vector<double>>>& errors,
                                 const std::vector<std::size_t>& clips, std::size_t method)
{
    std::vector<double> metres;
    for (const std::size_t clip : clips) {
        metres.insert(metres.end(), errors[clip][method].begin(), errors[clip][method].end());
    }
    return metres;
}

template <typename Samples>
std::vector<DistanceTable> distanceTables(const std::vector<TableSpec>& specs, const std::vector<ClipRun>& runs,
                                          const std::vector<ClipFacts>& facts, std::size_t methodCount,
                                          const Samples& samples);

// Clip indices per group value of one table, in natural order of the values.
std::vector<std::pair<std::string, std::vector<std::size_t>>> groupClips(const TableSpec& spec,
                                                                         const std::vector<ClipRun>& runs,
                                                                         const std::vector<ClipFacts>& facts)
{
    std::map<std::string, std::vector<std::size_t>, NaturalLess> groups;
    for (std::size_t i = 0; i < runs.size(); ++i) {
        if (!facts[i].inTable(spec)) {
            continue;
        }
        for (const std::string& value : spec.values(runs[i], facts[i])) {
            groups[value].push_back(i);
        }
    }
    return {groups.begin(), groups.end()};
}

template <typename Samples>
std::vector<DistanceTable> distanceTables(const std::vector<TableSpec>& specs, const std::vector<ClipRun>& runs,
                                          const std::vector<ClipFacts>& facts, std::size_t methodCount,
                                          const Samples& samples)
{
    std::vector<DistanceTable> tables;
    for (const TableSpec& spec : specs) {
        DistanceTable table{spec.key, spec.title, {}};
        for (const auto& [value, clips] : groupClips(spec, runs, facts)) {
            DistanceRow row{value, static_cast<int>(clips.size()), {}};
            for (std::size_t m = 0; m < methodCount; ++m) {
                row.methods.push_back(summarizeDistances(samples(clips, m)));
            }
            table.rows.push_back(std::move(row));
        }
        tables.push_back(std::move(table));
    }
    return tables;
}

// The height samples of the given clips for one method, merged.
HeightStats heightStats(const std::vector<std::vector<HeightSamples>>& samples, const std::vector<std::size_t>& clips,
                        std::size_t method)
{
    std::vector<const HeightSamples*> merged;
    for (const std::size_t clip : clips) {
        merged.push_back(&samples[clip][method]);
    }
    return summarizeHeights(merged);
}

// Height rows by scenario surface and lighting, plus the clips without relief.
void addHeightRows(const std::vector<ClipFacts>& facts, const std::vector<std::vector<HeightSamples>>& samples,
                   std::size_t methodCount, Report& report)
{
    const std::vector<std::string>& relief = report.options.reliefSurfaces;
    std::map<std::string, std::vector<std::size_t>, NaturalLess> groups;
    std::map<std::string, bool> groupRelief;
    std::vector<std::size_t> withoutRelief;
    for (std::size_t i = 0; i < facts.size(); ++i) {
        const std::string surface = facts[i].text("surface");
        const bool rough = std::find(relief.begin(), relief.end(), surface) != relief.end();
        const std::string value = surface + " " + facts[i].text("lighting");
        groups[value].push_back(i);
        groupRelief[value] = rough;
        if (!rough) {
            withoutRelief.push_back(i);
        }
    }
    for (std::size_t m = 0; m < methodCount; ++m) {
        report.heightWithoutRelief.push_back(heightStats(samples, withoutRelief, m));
    }
    for (const auto& [value, clips] : groups) {
        HeightRow row{value, static_cast<int>(clips.size()), groupRelief[value], {}};
        for (std::size_t m = 0; m < methodCount; ++m) {
            row.methods.push_back(heightStats(samples, clips, m));
        }
        report.height.push_back(std::move(row));
    }
}

}  // namespace

Expected<Report> buildReport(const std::vector<std::string>& methods, const std::vector<ClipRun>& runs,
                             const ReportOptions& options)
{
    Report report;
    report.methods = methods;
    report.options = options;
    const std::size_t methodCount = methods.size();
    std::vector<ClipFacts> facts;
    std::vector<std::vector<std::vector<double>>> errors;  // [clip][method]
    report.calibrationModes.assign(methodCount, {});
    std::vector<std::vector<HeightSamples>> heightSamples;  // [clip][method]
    for (const ClipRun& run : runs) {
        if (run.outcomes.size() != methodCount) {
            return Status::error(run.path + ": results for " + std::to_string(run.outcomes.size()) + " methods, expected " +
                                 std::to_string(methodCount));
        }
        std::vector<ClipScore> scores;
        std::vector<std::vector<double>> methodErrors;
        std::vector<HeightSamples> methodHeights;
        for (std::size_t m = 0; m < methodCount; ++m) {
            auto score = scoreClip(run.labels, run.meta.calibrationFrames, run.outcomes[m]);
            if (!score) {
                return Status::error(run.path + " (" + methods[m] + "): " + score.error());
            }
            score->calibrated = m >= run.calibrationErrors.size() || run.calibrationErrors[m].empty();
            if (m < run.calibrationModes.size() && !run.calibrationModes[m].empty()) {
                ++report.calibrationModes[m][run.calibrationModes[m]];
            }
            scores.push_back(*score);
            auto clipErrors = distanceErrors(run.labels, run.meta.calibrationFrames, run.outcomes[m]);
            if (!clipErrors) {
                return Status::error(run.path + " (" + methods[m] + "): " + clipErrors.error());
            }
            methodErrors.push_back(std::move(*clipErrors));
            auto clipHeights = heightErrors(run.labels, run.meta.calibrationFrames, run.outcomes[m], options.heightBand);
            if (!clipHeights) {
                return Status::error(run.path + " (" + methods[m] + "): " + clipHeights.error());
            }
            methodHeights.push_back(std::move(*clipHeights));
        }
        report.scores.push_back(std::move(scores));
        errors.push_back(std::move(methodErrors));
        std::vector<HeightStats> clipHeightStats;
        for (const HeightSamples& samples : methodHeights) {
            clipHeightStats.push_back(summarizeHeights({&samples}));
        }
        report.heights.push_back(std::move(clipHeightStats));
        heightSamples.push_back(std::move(methodHeights));
        facts.push_back(ClipFacts::of(run));
    }
    std::vector<std::size_t> all(runs.size());
    for (std::size_t i = 0; i < all.size(); ++i) {
        all[i] = i;
    }
    report.overall = {"all clips", static_cast<int>(runs.size()), std::vector<GroupCell>(methodCount)};
    for (std::size_t m = 0; m < methodCount; ++m) {
        for (const std::size_t clip : all) {
            addScore(report.overall.methods[m], report.scores[clip][m]);
        }
        report.overallLatency.push_back(summarizeLatency(latencySamples(runs, all, m)));
        report.overallFlagDistance.push_back(summarizeDistances(hitSamples(report.scores, all, m, &ClipScore::firstDetectionDistanceM)));
        report.overallDistanceError.push_back(summarizeDistances(errorSamples(errors, all, m)));
        report.overallFirstFlagError.push_back(summarizeDistances(hitSamples(report.scores, all, m, &ClipScore::firstDetectionDistanceErrorM)));
        report.overallHeight.push_back(heightStats(heightSamples, all, m));
    }
    addHeightRows(facts, heightSamples, methodCount, report);
    for (const TableSpec& spec : detectionTables()) {
        DetectionTable table{spec.key, spec.title, {}};
        for (const auto& [value, clips] : groupClips(spec, runs, facts)) {
            GroupRow row{value, static_cast<int>(clips.size()), std::vector<GroupCell>(methodCount)};
            for (std::size_t m = 0; m < methodCount; ++m) {
                for (const std::size_t clip : clips) {
                    addScore(row.methods[m], report.scores[clip][m]);
                }
            }
            table.rows.push_back(std::move(row));
        }
        report.detection.push_back(std::move(table));
    }
    for (const TableSpec& spec : latencyTables()) {
        LatencyTable table{spec.key, spec.title, {}};
        for (const auto& [value, clips] : groupClips(spec, runs, facts)) {
            LatencyRow row{value, static_cast<int>(clips.size()), {}};
            for (std::size_t m = 0; m < methodCount; ++m) {
                row.methods.push_back(summarizeLatency(latencySamples(runs, clips, m)));
            }
            table.rows.push_back(std::move(row));
        }
        report.latency.push_back(std::move(table));
    }
    report.flagDistance = distanceTables(flagDistanceTables(), runs, facts, methodCount,
                                         [&](const std::vector<std::size_t>& clips, std::size_t m) {
                                             return hitSamples(report.scores, clips, m, &ClipScore::firstDetectionDistanceM);
                                         });
    report.firstFlagError = distanceTables(firstFlagErrorTables(), runs, facts, methodCount,
                                           [&](const std::vector<std::size_t>& clips, std::size_t m) {
                                               return hitSamples(report.scores, clips, m, &ClipScore::firstDetectionDistanceErrorM);
                                           });
    report.distanceError = distanceTables(distanceErrorTables(), runs, facts, methodCount,
                                          [&](const std::vector<std::size_t>& clips, std::size_t m) {
                                              return errorSamples(errors, clips, m);
                                          });
    return report;
}

namespace {

constexpr int kLabelWidth = 26;
constexpr int kCellWidth = 24;

std::string pad(std::string text, int width)
{
    if (static_cast<int>(text.size()) > width) {
        text = text.substr(0, static_cast<std::size_t>(width - 1)) + "~";
    }
    return text + std::string(static_cast<std::size_t>(width - static_cast<int>(text.size())), ' ');
}

std::string detectionCell(const GroupCell& cell)
{
    char text[64];
    if (cell.attempts > 0) {
        std::snprintf(text, sizeof text, "%.2f %d/%d fa %.1f%%", cell.detectionRatio(), cell.hits, cell.attempts,
                      100.0 * cell.falseAlarmRate());
    } else {
        std::snprintf(text, sizeof text, "  -  0/0 fa %.1f%%", 100.0 * cell.falseAlarmRate());
    }
    return text;
}

std::string latencyCell(const LatencyStats& stats)
{
    char text[64];
    std::snprintf(text, sizeof text, "%.3f / %.3f", stats.medianMs, stats.p99Ms);
    return text;
}

// Two of a DistanceStats' figures with `digits` decimals and its sample
// count, "a / b (n)"; "-" without samples.
std::string distanceCell(const DistanceStats& stats, int digits, double DistanceStats::*first,
                         double DistanceStats::*second)
{
    if (stats.samples == 0) {
        return "-";
    }
    char text[64];
    std::snprintf(text, sizeof text, "%.*f / %.*f (%d)", digits, stats.*first, digits, stats.*second, stats.samples);
    return text;
}

// "min / median (n)" for flag distances, "median / p90 (n)" for errors.
std::string flagDistanceCell(const DistanceStats& stats)
{
    return distanceCell(stats, 2, &DistanceStats::minM, &DistanceStats::medianM);
}

std::string distanceErrorCell(const DistanceStats& stats)
{
    return distanceCell(stats, 3, &DistanceStats::medianM, &DistanceStats::p90M);
}

// Clips per calibration mode, most common first, e.g. "spot_lattice 150,
// weak_pattern 10"; "-" when no clip said.
std::string calibrationModesCell(const std::map<std::string, int>& modes)
{
    std::vector<std::pair<int, std::string>> byCount;
    for (const auto& [mode, clips] : modes) {
        byCount.emplace_back(-clips, mode);
    }
    std::sort(byCount.begin(), byCount.end());
    std::string text;
    for (const auto& [negative, mode] : byCount) {
        text += (text.empty() ? "" : ", ") + mode + " " + std::to_string(-negative);
    }
    return text.empty() ? "-" : text;
}

std::string headerLine(const std::string& first, const std::vector<std::string>& methods, int cellWidth = kCellWidth)
{
    std::string line = pad(first, kLabelWidth) + pad("clips", 6);
    for (const std::string& method : methods) {
        line += "| " + pad(method, cellWidth);
    }
    return line + "\n";
}

constexpr int kHeightCellWidth = 46;

// Why a method has no height figures, or "" when it has some.
std::string heightGap(const HeightStats& stats)
{
    if (stats.heights == DotHeights::None) {
        return "no dot heights";
    }
    if (stats.heights == DotHeights::Normalised) {
        return "not metric";
    }
    return stats.samples == 0 ? "no dot in the band" : "";
}

// "rms / median|e| / p95|e| / bias (dots, coverage %)", millimetres.
std::string heightCell(const HeightStats& stats)
{
    if (std::string gap = heightGap(stats); !gap.empty()) {
        return gap;
    }
    char text[128];
    std::snprintf(text, sizeof text, "%.1f / %.1f / %.1f / %+.1f (%d, %.1f %%)", 1000.0 * stats.rmsM,
                  1000.0 * stats.medianAbsM, 1000.0 * stats.p95AbsM, 1000.0 * stats.biasM, stats.samples,
                  100.0 * stats.coverage);
    return text;
}

// "rms / p95|e| (coverage %)", millimetres (the overall table's line).
std::string heightSummaryCell(const HeightStats& stats)
{
    if (std::string gap = heightGap(stats); !gap.empty()) {
        return gap;
    }
    char text[64];
    std::snprintf(text, sizeof text, "%.1f / %.1f (%.0f %%)", 1000.0 * stats.rmsM, 1000.0 * stats.p95AbsM,
                  100.0 * stats.coverage);
    return text;
}

std::string bandText(const HeightBand& band)
{
    char text[64];
    std::snprintf(text, sizeof text, "%g-%g m", band.nearM, band.farM);
    return text;
}

std::string formatHeights(const Report& report)
{
    std::string out = "\nHeight error of the found dots " + bandText(report.options.heightBand) +
                      " ahead on clear frames before any obstacle, mm, rms / median|e| / p95|e| / bias (dots, coverage: their "
                      "share of the grid's dots in the band); "
                      "truth: the ground plane (0 m)\n" +
                      headerLine("surface lighting", report.methods, kHeightCellWidth);
    bool anyRelief = false;
    const auto line = [&](const std::string& label, int clips, const std::vector<HeightStats>& methods) {
        std::string text = pad(label, kLabelWidth) + pad(std::to_string(clips), 6);
        for (const HeightStats& stats : methods) {
            text += "| " + pad(heightCell(stats), kHeightCellWidth);
        }
        out += text + "\n";
    };
    int withoutRelief = 0;
    for (const HeightRow& row : report.height) {
        withoutRelief += row.relief ? 0 : row.clips;
    }
    line(report.overall.value, report.overall.clips, report.overallHeight);
    line("flat (without relief)", withoutRelief, report.heightWithoutRelief);
    for (const HeightRow& row : report.height) {
        anyRelief = anyRelief || row.relief;
        line(row.value + (row.relief ? " *" : ""), row.clips, row.methods);
    }
    if (anyRelief) {
        out += "* includes real relief: the clips do not carry the ground's own relief, which counts as error "
               "(--relief-surfaces)\n";
    }
    return out;
}

}  // namespace

std::string formatReport(const Report& report)
{
    std::string out;
    out += "Overall: detection ratio (hits/attempts), false alarm rate (fa) on clear frames\n";
    out += headerLine("", report.methods);
    std::string line = pad(report.overall.value, kLabelWidth) + pad(std::to_string(report.overall.clips), 6);
    for (const GroupCell& cell : report.overall.methods) {
        line += "| " + pad(detectionCell(cell), kCellWidth);
    }
    out += line + "\n";
    // One overall line per figure: a label, then each method's cell.
    const auto overallLine = [&](const char* label, const auto& values, const auto& cell) {
        std::string text = pad(label, kLabelWidth) + pad("", 6);
        for (const auto& value : values) {
            text += "| " + pad(cell(value), kCellWidth);
        }
        out += text + "\n";
    };
    overallLine("calibration failed", report.overall.methods,
                [](const GroupCell& cell) { return std::to_string(cell.calibrationFailures) + " clip(s)"; });
    overallLine("latency ms median / p99", report.overallLatency, latencyCell);
    overallLine("flagged at m min / median", report.overallFlagDistance, flagDistanceCell);
    overallLine("first-flag dist. error m", report.overallFirstFlagError, distanceErrorCell);
    overallLine("distance error m", report.overallDistanceError, distanceErrorCell);
    overallLine("height mm rms/p95, flat", report.heightWithoutRelief, heightSummaryCell);
    // How each method calibrated, one line per method (the cells are too
    // narrow for the modes' names).
    bool anyMode = false;
    for (const auto& modes : report.calibrationModes) {
        anyMode = anyMode || !modes.empty();
    }
    if (anyMode) {
        out += "calibrated as (clips per mode)\n";
        for (std::size_t m = 0; m < report.methods.size() && m < report.calibrationModes.size(); ++m) {
            out += "  " + pad(report.methods[m], kLabelWidth - 2) + calibrationModesCell(report.calibrationModes[m]) + "\n";
        }
    }
    for (const DetectionTable& table : report.detection) {
        out += "\n" + table.title + "\n" + headerLine(table.key, report.methods);
        if (table.rows.empty()) {
            out += "(no clips)\n";
        }
        for (const GroupRow& row : table.rows) {
            line = pad(row.value, kLabelWidth) + pad(std::to_string(row.clips), 6);
            for (const GroupCell& cell : row.methods) {
                line += "| " + pad(detectionCell(cell), kCellWidth);
            }
            out += line + "\n";
        }
    }
    for (const LatencyTable& table : report.latency) {
        out += "\n" + table.title + "\n" + headerLine(table.key, report.methods);
        if (table.rows.empty()) {
            out += "(no clips)\n";
        }
        for (const LatencyRow& row : table.rows) {
            line = pad(row.value, kLabelWidth) + pad(std::to_string(row.clips), 6);
            for (const LatencyStats& stats : row.methods) {
                line += "| " + pad(latencyCell(stats), kCellWidth);
            }
            out += line + "\n";
        }
    }
    const auto formatDistances = [&](const std::vector<DistanceTable>& tables, auto cell) {
        for (const DistanceTable& table : tables) {
            out += "\n" + table.title + "\n" + headerLine(table.key, report.methods);
            if (table.rows.empty()) {
                out += "(no clips)\n";
            }
            for (const DistanceRow& row : table.rows) {
                std::string text = pad(row.value, kLabelWidth) + pad(std::to_string(row.clips), 6);
                for (const DistanceStats& stats : row.methods) {
                    text += "| " + pad(cell(stats), kCellWidth);
                }
                out += text + "\n";
            }
        }
    };
    formatDistances(report.flagDistance, flagDistanceCell);
    formatDistances(report.firstFlagError, distanceErrorCell);
    formatDistances(report.distanceError, distanceErrorCell);
    out += formatHeights(report);
    return out;
}

namespace {

json cellJson(const GroupCell& cell)
{
    return {{"attempts", cell.attempts},
            {"hits", cell.hits},
            {"detection_ratio", cell.attempts > 0 ? json(cell.detectionRatio()) : json(nullptr)},
            {"scored_clear_frames", cell.scoredClearFrames},
            {"false_alarm_frames", cell.falseAlarmFrames},
            {"false_alarm_rate", cell.scoredClearFrames > 0 ? json(cell.falseAlarmRate()) : json(nullptr)},
            {"calibration_failures", cell.calibrationFailures}};
}

json latencyJson(const LatencyStats& stats)
{
    return {{"frames", stats.frames}, {"median_ms", stats.medianMs}, {"p99_ms", stats.p99Ms}, {"max_ms", stats.maxMs}};
}

json distanceJson(const DistanceStats& stats)
{
    if (stats.samples == 0) {
        return {{"samples", 0}, {"min_m", nullptr}, {"median_m", nullptr}, {"p90_m", nullptr}, {"max_m", nullptr}};
    }
    return {{"samples", stats.samples},
            {"min_m", stats.minM},
            {"median_m", stats.medianM},
            {"p90_m", stats.p90M},
            {"max_m", stats.maxM}};
}

json heightJson(const HeightStats& stats)
{
    json object = {{"heights", toString(stats.heights)}, {"frames", stats.frames}, {"samples", stats.samples}};
    const bool any = stats.samples > 0;
    object["rms_m"] = any ? json(stats.rmsM) : json(nullptr);
    object["median_abs_m"] = any ? json(stats.medianAbsM) : json(nullptr);
    object["p95_abs_m"] = any ? json(stats.p95AbsM) : json(nullptr);
    object["bias_m"] = any ? json(stats.biasM) : json(nullptr);
    object["max_abs_m"] = any ? json(stats.maxAbsM) : json(nullptr);
    object["band_dots"] = stats.bandDots;
    object["coverage"] = any ? json(stats.coverage) : json(nullptr);
    return object;
}

json scoreJson(const ClipScore& score)
{
    return {{"attempt", score.attempt},
            {"hit", score.hit},
            {"early_false_alarm", score.earlyFalseAlarm},
            {"first_obstacle_frame", score.firstObstacleFrame},
            {"grace_frame", score.graceFrame},
            {"first_detection_frame", score.firstDetectionFrame},
            {"first_detection_distance_m",
             score.firstDetectionDistanceM ? json(*score.firstDetectionDistanceM) : json(nullptr)},
            {"first_detection_distance_error_m",
             score.firstDetectionDistanceErrorM ? json(*score.firstDetectionDistanceErrorM) : json(nullptr)},
            {"obstacle_frames", score.obstacleFrames},
            {"detected_obstacle_frames", score.detectedObstacleFrames},
            {"scored_clear_frames", score.scoredClearFrames},
            {"false_alarm_frames", score.falseAlarmFrames},
            {"calibrated", score.calibrated}};
}

json methodsJson(const std::vector<std::string>& methods, const auto& values, const auto& toJson)
{
    json object = json::object();
    for (std::size_t m = 0; m < methods.size() && m < values.size(); ++m) {
        object[methods[m]] = toJson(values[m]);
    }
    return object;
}

json distanceTablesJson(const std::vector<std::string>& methods, const std::vector<DistanceTable>& tables)
{
    json array = json::array();
    for (const DistanceTable& table : tables) {
        json rows = json::array();
        for (const DistanceRow& row : table.rows) {
            rows.push_back(
                {{"value", row.value}, {"clips", row.clips}, {"methods", methodsJson(methods, row.methods, distanceJson)}});
        }
        array.push_back({{"key", table.key}, {"title", table.title}, {"rows", rows}});
    }
    return array;
}

}  // namespace

std::string reportJson(const Report& report, const std::vector<ClipRun>& runs)
{
    json root;
    root["methods"] = report.methods;
    json overall = methodsJson(report.methods, report.overall.methods, cellJson);
    for (std::size_t m = 0; m < report.methods.size(); ++m) {
        overall[report.methods[m]]["latency"] = latencyJson(report.overallLatency[m]);
        overall[report.methods[m]]["first_detection_distance"] = distanceJson(report.overallFlagDistance[m]);
        overall[report.methods[m]]["distance_error"] = distanceJson(report.overallDistanceError[m]);
        overall[report.methods[m]]["first_detection_distance_error"] = distanceJson(report.overallFirstFlagError[m]);
        overall[report.methods[m]]["calibration_modes"] =
            m < report.calibrationModes.size() ? json(report.calibrationModes[m]) : json::object();
    }
    root["overall"] = {{"clips", report.overall.clips}, {"methods", overall}};
    json detection = json::array();
    for (const DetectionTable& table : report.detection) {
        json rows = json::array();
        for (const GroupRow& row : table.rows) {
            rows.push_back({{"value", row.value}, {"clips", row.clips},
                            {"methods", methodsJson(report.methods, row.methods, cellJson)}});
        }
        detection.push_back({{"key", table.key}, {"title", table.title}, {"rows", rows}});
    }
    root["detection_tables"] = detection;
    json latency = json::array();
    for (const LatencyTable& table : report.latency) {
        json rows = json::array();
        for (const LatencyRow& row : table.rows) {
            rows.push_back({{"value", row.value}, {"clips", row.clips},
                            {"methods", methodsJson(report.methods, row.methods, latencyJson)}});
        }
        latency.push_back({{"key", table.key}, {"title", table.title}, {"rows", rows}});
    }
    root["latency_tables"] = latency;
    root["first_detection_distance_tables"] = distanceTablesJson(report.methods, report.flagDistance);
    root["first_detection_distance_error_tables"] = distanceTablesJson(report.methods, report.firstFlagError);
    root["distance_error_tables"] = distanceTablesJson(report.methods, report.distanceError);
    json heightRows = json::array();
    for (const HeightRow& row : report.height) {
        heightRows.push_back({{"value", row.value},
                              {"clips", row.clips},
                              {"relief", row.relief},
                              {"methods", methodsJson(report.methods, row.methods, heightJson)}});
    }
    root["height_error"] = {{"band_m", {{"near", report.options.heightBand.nearM}, {"far", report.options.heightBand.farM}}},
                            {"truth", "ground plane"},
                            {"relief_surfaces", report.options.reliefSurfaces},
                            {"overall", methodsJson(report.methods, report.overallHeight, heightJson)},
                            {"without_relief", methodsJson(report.methods, report.heightWithoutRelief, heightJson)},
                            {"rows", heightRows}};
    json clips = json::array();
    for (std::size_t i = 0; i < runs.size() && i < report.scores.size(); ++i) {
        const ClipRun& run = runs[i];
        json methods = methodsJson(report.methods, report.scores[i], scoreJson);
        for (std::size_t m = 0; m < report.methods.size(); ++m) {
            std::vector<double> ms;
            for (const FrameOutcome& frame : run.outcomes[m]) {
                if (frame.ready) {
                    ms.push_back(frame.ms);
                }
            }
            json& entry = methods[report.methods[m]];
            entry["latency"] = latencyJson(summarizeLatency(std::move(ms)));
            auto errors = distanceErrors(run.labels, run.meta.calibrationFrames, run.outcomes[m]);
            entry["distance_error"] = distanceJson(summarizeDistances(errors ? std::move(*errors) : std::vector<double>{}));
            const bool failed = m < run.calibrationErrors.size() && !run.calibrationErrors[m].empty();
            entry["calibration_error"] = failed ? json(run.calibrationErrors[m]) : json(nullptr);
            const bool saidMode = m < run.calibrationModes.size() && !run.calibrationModes[m].empty();
            entry["calibration_mode"] = saidMode ? json(run.calibrationModes[m]) : json(nullptr);
            if (i < report.heights.size() && m < report.heights[i].size()) {
                entry["height_error"] = heightJson(report.heights[i][m]);
            }
        }
        clips.push_back({{"name", run.name},
                         {"path", run.path},
                         {"frames", run.labels.size()},
                         {"calibration_frames", run.meta.calibrationFrames},
                         {"scenario", json::parse(run.meta.scenarioJson, nullptr, false)},
                         {"methods", methods}});
    }
    root["clips"] = clips;
    return root.dump(2) + "\n";
}

}  // namespace activelight::eval
