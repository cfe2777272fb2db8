// labels.csv: the strict reader and the writer (header, 3-decimal t_s, empty distance when clear).
#include "activelight/media/clip.h"

#include "file_util.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace activelight::media {

namespace {

constexpr std::string_view kHeader = "frame,t_s,obstacle,kind,distance_m";
// Sanity bounds: a clip of more than three years, or an obstacle 1000 km away,
// is a corrupt file (and keeps formatted rows short).
constexpr double kMaxTimeS = 1e8;
constexpr double kMaxDistanceM = 1e6;

std::vector<std::string_view> splitFields(std::string_view line)
{
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        fields.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
        if (comma == std::string_view::npos) {
            return fields;
        }
        start = comma + 1;
    }
}

bool parseInt(std::string_view text, int& value)
{
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

bool parseDouble(std::string_view text, double& value)
{
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    return ec == std::errc() && end == text.data() + text.size() && !text.empty() && std::isfinite(value);
}

// Parses one data row; returns the problem, or an empty string.
std::string parseRow(std::string_view line, int expectedFrame, double previousT, LabelRow& row)
{
    const auto fields = splitFields(line);
    if (fields.size() != 5) {
        return "expected 5 comma-separated fields (" + std::string(kHeader) + "), found " +
               std::to_string(fields.size());
    }
    if (!parseInt(fields[0], row.frame) || row.frame != expectedFrame) {
        return "frame is '" + std::string(fields[0]) + "', expected " + std::to_string(expectedFrame) +
               " (rows are one per frame, in order from 0)";
    }
    if (!parseDouble(fields[1], row.tS) || row.tS < 0.0 || row.tS > kMaxTimeS || row.tS < previousT) {
        return "t_s is '" + std::string(fields[1]) + "', expected seconds in [0, 1e8], not decreasing";
    }
    if (fields[2] != "0" && fields[2] != "1") {
        return "obstacle is '" + std::string(fields[2]) + "', expected 0 or 1";
    }
    row.obstacle = fields[2] == "1";
    row.kind = std::string(fields[3]);
    if (row.obstacle ? (row.kind != "positive" && row.kind != "negative") : row.kind != "none") {
        return "kind is '" + row.kind + "', expected " +
               (row.obstacle ? "positive or negative when obstacle is 1" : "none when obstacle is 0");
    }
    row.distanceM.reset();
    if (!fields[4].empty()) {
        double distance = 0.0;
        if (!row.obstacle) {
            return "distance_m is '" + std::string(fields[4]) + "', expected empty when obstacle is 0";
        }
        if (!parseDouble(fields[4], distance) || distance < 0.0 || distance > kMaxDistanceM) {
            return "distance_m is '" + std::string(fields[4]) + "', expected metres in [0, 1e6] or empty";
        }
        row.distanceM = distance;
    }
    return {};
}

}  // namespace

Expected<std::vector<LabelRow>> readLabels(const std::string& labelsCsvPath)
{
    auto text = readBoundedFile(labelsCsvPath, kMaxLabelsCsvBytes);
    if (!text) {
        return text.status();
    }
    return parseLabels(*text, labelsCsvPath);
}

Expected<std::vector<LabelRow>> parseLabels(std::string_view text, const std::string& labelsCsvPath)
{
    if (text.size() > kMaxLabelsCsvBytes) {
        return Status::error(labelsCsvPath + ": text is " + std::to_string(text.size()) + " bytes, more than the " +
                             std::to_string(kMaxLabelsCsvBytes) + " allowed");
    }
    std::vector<LabelRow> rows;
    std::string_view rest(text);
    int lineNumber = 0;
    double previousT = 0.0;
    while (!rest.empty()) {
        const std::size_t newline = rest.find('\n');
        std::string_view line = rest.substr(0, newline);
        rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
        ++lineNumber;
        const std::string where = labelsCsvPath + ": line " + std::to_string(lineNumber) + ": ";
        if (line.size() > kMaxLabelsLineBytes) {
            return Status::error(where + "line is longer than " + std::to_string(kMaxLabelsLineBytes) +
                                 " bytes");
        }
        if (!line.empty() && line.back() == '\r') {
            line.remove_suffix(1);
        }
        if (lineNumber == 1) {
            if (line != kHeader) {
                return Status::error(where + "header is '" + std::string(line) + "', expected '" +
                                     std::string(kHeader) + "'");
            }
            continue;
        }
        if (line.empty()) {
            if (rest.empty()) {
                break;  // final newline
            }
            return Status::error(where + "empty line inside the table");
        }
        LabelRow row;
        if (std::string problem = parseRow(line, static_cast<int>(rows.size()), previousT, row); !problem.empty()) {
            return Status::error(where + problem);
        }
        previousT = row.tS;
        rows.push_back(std::move(row));
    }
    if (lineNumber == 0) {
        return Status::error(labelsCsvPath + ": file is empty, expected the header '" + std::string(kHeader) + "'");
    }
    return rows;
}

Status writeLabels(const std::vector<LabelRow>& rows, const std::string& labelsCsvPath)
{
    auto text = formatLabels(rows, labelsCsvPath);
    if (!text) {
        return text.status();
    }
    return writeFileAtomically(labelsCsvPath, *text);
}

Expected<std::string> formatLabels(const std::vector<LabelRow>& rows, const std::string& labelsCsvPath)
{
    std::string out(kHeader);
    out += '\n';
    char line[128];
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const LabelRow& row = rows[i];
        const std::string where = labelsCsvPath + ": row for frame " + std::to_string(row.frame) + ": ";
        if (row.frame != static_cast<int>(i)) {
            return Status::error(where + "expected frame " + std::to_string(i) + " (one row per frame, in order)");
        }
        const bool kindOk = row.obstacle ? (row.kind == "positive" || row.kind == "negative") : row.kind == "none";
        if (!kindOk) {
            return Status::error(where + "kind '" + row.kind + "' does not match obstacle " +
                                 (row.obstacle ? "1" : "0"));
        }
        const bool timeOk = std::isfinite(row.tS) && row.tS >= 0.0 && row.tS <= kMaxTimeS;
        const bool distanceOk = !row.distanceM || (row.obstacle && std::isfinite(*row.distanceM) &&
                                                   *row.distanceM >= 0.0 && *row.distanceM <= kMaxDistanceM);
        if (!timeOk || !distanceOk) {
            return Status::error(where + "t_s must be in [0, 1e8] s and distance_m in [0, 1e6] m, set only for "
                                         "obstacles");
        }
        int length = 0;
        if (row.distanceM) {
            length = std::snprintf(line, sizeof line, "%d,%.3f,%d,%s,%.2f\n", row.frame, row.tS, row.obstacle ? 1 : 0,
                                   row.kind.c_str(), *row.distanceM);
        } else {
            length = std::snprintf(line, sizeof line, "%d,%.3f,%d,%s,\n", row.frame, row.tS, row.obstacle ? 1 : 0,
                                   row.kind.c_str());
        }
        if (length <= 0 || static_cast<std::size_t>(length) >= sizeof line) {
            return Status::error(where + "cannot format the row");
        }
        out.append(line, static_cast<std::size_t>(length));
    }
    return out;
}

}  // namespace activelight::media
