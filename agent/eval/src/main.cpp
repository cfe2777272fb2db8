// activelight-eval: replays clips through the detectors, scores them against
// labels.csv and prints the thesis' Chapter 5 tables (see docs/eval.md).
#include "clip_runner.h"
#include "detector_setup.h"

#include "activelight/eval/frames_csv.h"
#include "activelight/eval/report.h"
#include "activelight/media/clip.h"
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"

#include <CLI/CLI.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

namespace activelight::evaltool {
namespace {

constexpr int kExitUsage = 1;      // bad option, method, path, profile or rig
constexpr int kExitClipFailed = 2;  // some clips could not be evaluated

struct CliOptions {
    std::string method;
    std::string profile;
    std::string rig;
    std::string framesCsv;
    std::string json;
    std::string heightBand = "2,3";
    std::vector<std::string> reliefSurfaces = eval::ReportOptions{}.reliefSurfaces;
    int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
    bool quiet = false;
    std::vector<std::string> inputs;
};

int fail(const std::string& message)
{
    std::fprintf(stderr, "activelight-eval: %s\n", message.c_str());
    return kExitUsage;
}

std::string joined(const std::vector<std::string>& items)
{
    std::string text;
    for (const std::string& item : items) {
        text += (text.empty() ? "" : ", ") + item;
    }
    return text;
}

// "all", one name or a comma-separated list of registered detectors.
Expected<std::vector<std::string>> resolveMethods(const std::string& spec)
{
    const std::vector<std::string> known = vision::detectorNames();
    if (spec == "all") {
        return known;
    }
    std::vector<std::string> methods;
    std::stringstream stream(spec);
    for (std::string name; std::getline(stream, name, ',');) {
        if (std::find(known.begin(), known.end(), name) == known.end()) {
            return Status::error("unknown method '" + name + "' (known: " + joined(known) + ", or all)");
        }
        if (std::find(methods.begin(), methods.end(), name) == methods.end()) {
            methods.push_back(name);
        }
    }
    if (methods.empty()) {
        return Status::error("--method needs a detector name (known: " + joined(known) + ", or all)");
    }
    return methods;
}

// Every clip under the arguments, each once, in argument then path order.
Expected<std::vector<std::string>> collectClips(const std::vector<std::string>& inputs)
{
    std::vector<std::string> clips;
    std::set<std::string> seen;
    for (const std::string& input : inputs) {
        std::error_code ec;
        if (!std::filesystem::exists(input, ec)) {
            return Status::error(input + ": no such clip or directory");
        }
        const std::vector<std::string> found = media::findClips(input);
        if (found.empty()) {
            return Status::error(input + ": no clips found (a clip folder holds video.avi and meta.json)");
        }
        for (const std::string& clip : found) {
            const std::string key = std::filesystem::weakly_canonical(clip, ec).string();
            if (seen.insert(ec ? clip : key).second) {
                clips.push_back(clip);
            }
        }
    }
    return clips;
}

Status writeText(const std::string& path, const std::string& text)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    return out ? Status::ok() : Status::error(path + ": cannot write");
}

Status writeOutputs(const CliOptions& cli, const eval::Report& report, const std::vector<eval::ClipRun>& runs)
{
    if (!cli.framesCsv.empty()) {
        for (std::size_t m = 0; m < report.methods.size(); ++m) {
            std::vector<eval::FramesCsvClip> clips;
            for (const eval::ClipRun& run : runs) {
                clips.push_back({run.name, &run.outcomes[m]});
            }
            const std::string path =
                report.methods.size() == 1 ? cli.framesCsv : eval::perMethodPath(cli.framesCsv, report.methods[m]);
            if (Status status = eval::writeFramesCsv(path, clips); !status) {
                return status;
            }
        }
    }
    if (!cli.json.empty()) {
        return writeText(cli.json, eval::reportJson(report, runs));
    }
    return Status::ok();
}

// Checked before the (possibly long) run: the folders receiving the outputs exist.
Status checkOutputFolders(const CliOptions& cli)
{
    for (const std::string& path : {cli.framesCsv, cli.json}) {
        if (path.empty()) {
            continue;
        }
        const std::filesystem::path parent = std::filesystem::path(path).parent_path();
        std::error_code ec;
        if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
            return Status::error(path + ": folder " + parent.string() + " does not exist");
        }
    }
    return Status::ok();
}

void addOptions(CLI::App& app, CliOptions& cli)
{
    app.add_option("--method,-m", cli.method,
                   "Detector to evaluate: " + joined(vision::detectorNames()) +
                       ", a comma-separated list, or 'all' (side by side)")
        ->required();
    app.add_option("--profile", cli.profile, "Parameter profile (YAML/JSON) applied to every detector");
    app.add_option("--rig", cli.rig,
                   "Rig calibration (JSON/YAML) for every clip; default CLIP/rig.json or CLIP/rig.yaml if present");
    app.add_option("--frames-csv", cli.framesCsv,
                   "Write per-frame results 'clip,frame,obstacle,kind,ms'; with several methods one file each, "
                   "named OUT_<method>.csv");
    app.add_option("--json", cli.json, "Write the tables and per-clip scores as JSON");
    app.add_option("--height-band", cli.heightBand,
                   "NEAR,FAR: metres ahead of the rover front of the dots whose clear-frame heights are scored "
                   "(default 2,3)");
    app.add_option("--relief-surfaces", cli.reliefSurfaces,
                   "Scenario surfaces whose ground has relief the clips do not carry: height rows marked, left out "
                   "of the flat figure (default grass,mud_rock,sand; 'none' for no such surface)")
        ->delimiter(',');
    app.add_option("--jobs,-j", cli.jobs, "Clips evaluated in parallel (default: hardware threads)")
        ->check(CLI::Range(1, 256));
    app.add_flag("--quiet,-q", cli.quiet, "No per-clip progress on stderr");
    app.add_option("clips", cli.inputs, "Clip folders, or directories searched for clips")->required();
}

int run(const CliOptions& cli)
{
    auto methods = resolveMethods(cli.method);
    if (!methods) {
        return fail(methods.error());
    }
    if (Status status = checkOutputFolders(cli); !status) {
        return fail(status.message());
    }
    eval::ReportOptions reportOptions;
    auto band = eval::parseHeightBand(cli.heightBand);
    if (!band) {
        return fail(band.error());
    }
    reportOptions.heightBand = *band;
    reportOptions.reliefSurfaces.clear();
    for (const std::string& surface : cli.reliefSurfaces) {
        if (surface != "none" && !surface.empty()) {
            reportOptions.reliefSurfaces.push_back(surface);
        }
    }
    auto clips = collectClips(cli.inputs);
    if (!clips) {
        return fail(clips.error());
    }
    RunOptions options;
    options.methods = *methods;
    options.heightBand = reportOptions.heightBand;
    options.jobs = cli.jobs;
    options.progress = !cli.quiet;
    if (!cli.rig.empty()) {
        auto rig = vision::loadRigCalibration(cli.rig);
        if (!rig) {
            return fail(rig.error());
        }
        options.rig = *rig;
    }
    auto factory = makeDetectorFactory(cli.profile);
    if (!factory) {
        return fail(factory.error());
    }
    options.makeDetector = *factory;
    // One core per detector: latency figures are single-core and clips, not
    // OpenCV's internal threads, use the machine's cores.
    cv::setNumThreads(1);
    if (!cli.quiet) {
        std::fprintf(stderr, "activelight-eval: %zu clip(s), method(s) %s, %d job(s)\n", clips->size(),
                     joined(*methods).c_str(), cli.jobs);
    }
    std::vector<eval::ClipRun> runs;
    std::vector<std::string> errors;
    for (ClipOutcome& outcome : runClips(*clips, options)) {
        for (std::size_t m = 0; outcome.run && m < outcome.run->calibrationErrors.size(); ++m) {
            if (!outcome.run->calibrationErrors[m].empty()) {
                std::fprintf(stderr, "activelight-eval: %s: %s calibration failed (%s); scored as no detection\n",
                             outcome.clipDir.c_str(), (*methods)[m].c_str(),
                             outcome.run->calibrationErrors[m].c_str());
            }
        }
        if (outcome.run) {
            runs.push_back(std::move(*outcome.run));
        } else {
            errors.push_back(outcome.error);
        }
    }
    for (const std::string& error : errors) {
        std::fprintf(stderr, "activelight-eval: clip failed: %s\n", error.c_str());
    }
    if (runs.empty()) {
        std::fprintf(stderr, "activelight-eval: no clip could be evaluated\n");
        return kExitClipFailed;
    }
    auto report = eval::buildReport(*methods, runs, reportOptions);
    if (!report) {
        return fail(report.error());
    }
    std::fputs(eval::formatReport(*report).c_str(), stdout);
    if (Status status = writeOutputs(cli, *report, runs); !status) {
        return fail(status.message());
    }
    if (!errors.empty()) {
        std::fprintf(stderr, "activelight-eval: %zu of %zu clip(s) failed\n", errors.size(), clips->size());
        return kExitClipFailed;
    }
    return 0;
}

}  // namespace
}  // namespace activelight::evaltool

int main(int argc, char** argv)
{
    CLI::App app{"activelight-eval: replays clips through the obstacle detectors, scores them against the "
                 "clips' labels and prints the thesis' Chapter 5 tables (docs/eval.md)."};
    activelight::evaltool::CliOptions cli;
    activelight::evaltool::addOptions(app, cli);
    CLI11_PARSE(app, argc, argv);
    return activelight::evaltool::run(cli);
}
