// activelight-sim: renders scenario clips, the thesis' test matrix, contact
// sheets and rig calibration files.
#include "clip_render.h"

#include "activelight/sim/contact_sheet.h"
#include "activelight/sim/matrix.h"
#include "activelight/sim/rig.h"
#include "activelight/sim/scenario.h"
#include "activelight/vision/rig_calibration.h"

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

namespace {

using namespace activelight;

Expected<sim::Scenario> load(const std::string& nameOrPath, std::optional<unsigned> seed)
{
    auto path = sim::findScenarioFile(nameOrPath);
    if (!path) {
        return path.status();
    }
    auto s = sim::loadScenario(*path);
    if (s && seed) {
        s->seed = *seed;
    }
    return s;
}

int fail(const Status& s)
{
    std::cerr << "activelight-sim: " << s.message() << "\n";
    return 1;
}

int runRender(const std::string& scenario, const std::string& out, std::optional<unsigned> seed)
{
    auto s = load(scenario, seed);
    if (!s) {
        return fail(s.status());
    }
    sim::ClipStats stats;
    if (auto st = sim::renderClip(*s, out, &stats); !st) {
        return fail(st);
    }
    std::printf("%s: %d frames (%d with obstacle), render %.2f ms/frame, JPEG %.2f ms/frame\n", out.c_str(),
                stats.frames, stats.obstacleFrames, stats.renderMs / stats.frames, stats.encodeMs / stats.frames);
    return 0;
}

int runMatrix(int seeds, const std::string& out, int threads, const std::vector<std::string>& tables, bool list)
{
    std::vector<sim::Scenario> runs = sim::thesisMatrix(seeds);
    if (!tables.empty()) {
        std::erase_if(runs, [&](const sim::Scenario& s) {
            return std::none_of(s.tables.begin(), s.tables.end(), [&](const std::string& t) {
                return std::find(tables.begin(), tables.end(), t) != tables.end();
            });
        });
    }
    if (list) {
        for (const auto& s : runs) {
            std::printf("%s\n", s.folderName().c_str());
        }
        return 0;
    }
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    size_t done = 0;
    long frames = 0;
    double renderMs = 0, encodeMs = 0;
    const Status st = sim::renderMany(runs, out, threads, [&](const sim::Scenario& s, const sim::ClipStats& c) {
        ++done;
        frames += c.frames;
        renderMs += c.renderMs;
        encodeMs += c.encodeMs;
        std::printf("[%zu/%zu] %s (%d frames)\n", done, runs.size(), s.folderName().c_str(), c.frames);
        std::fflush(stdout);
    });
    if (!st) {
        return fail(st);
    }
    std::printf("%zu clips, %ld frames in %s; render %.2f ms/frame, JPEG %.2f ms/frame\n", runs.size(), frames,
                out.c_str(), renderMs / std::max(1L, frames), encodeMs / std::max(1L, frames));
    return 0;
}

int runPreview(const std::string& scenario, const std::string& out, int cols, int rows)
{
    auto s = load(scenario, std::nullopt);
    if (!s) {
        return fail(s.status());
    }
    auto sheet = sim::renderContactSheet(*s, cols, rows);
    if (!sheet) {
        return fail(sheet.status());
    }
    if (!cv::imwrite(out, *sheet)) {
        return fail(Status::error(out + ": cannot write image"));
    }
    std::printf("%s: %dx%d contact sheet\n", out.c_str(), sheet->cols, sheet->rows);
    return 0;
}

int runRig(const std::string& scenario, const std::string& resolution, const std::string& out)
{
    sim::Scenario s;
    if (!scenario.empty()) {
        auto loaded = load(scenario, std::nullopt);
        if (!loaded) {
            return fail(loaded.status());
        }
        s = *loaded;
    }
    if (!resolution.empty()) {
        auto parsed = sim::parseScenario("camera: {resolution: " + resolution + "}", "--resolution");
        if (!parsed) {
            return fail(parsed.status());
        }
        s.camera.width = parsed->camera.width;
        s.camera.height = parsed->camera.height;
    }
    const vision::RigCalibration rig = sim::buildRig(s.rig, s.camera.width, s.camera.height);
    if (auto st = vision::saveRigCalibration(rig, out); !st) {
        return fail(st);
    }
    std::printf("%s: rig calibration for %dx%d (fx %.1f px, %dx%d beams)\n", out.c_str(), rig.width, rig.height,
                rig.fx, rig.rows, rig.cols);
    return 0;
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"activelight-sim: physically based laser-scene simulator (see docs/sim.md)"};
    app.require_subcommand(1);

    std::string scenario, out, resolution;
    std::optional<unsigned> seed;
    auto* render = app.add_subcommand("render", "Render one scenario into a clip folder");
    render->add_option("scenario", scenario, "Scenario YAML file or name in resources/scenarios")->required();
    render->add_option("outdir", out, "Clip folder to write")->required();
    render->add_option("--seed", seed, "Override the scenario's seed");

    int seeds = 1, threads = 2;
    std::vector<std::string> tables;
    bool list = false;
    auto* matrix = app.add_subcommand("matrix", "Render the thesis test matrix plus obstacle-free runs");
    matrix->add_option("--seeds", seeds, "Runs per condition (seeds 1..N)")->check(CLI::Range(1, 100));
    matrix->add_option("--threads", threads, "Clips rendered in parallel")->check(CLI::Range(1, 16));
    matrix->add_option("--table", tables, "Only runs of these tables (5-16, lighting, clear)");
    matrix->add_flag("--list", list, "Print the clip folder names and stop");
    matrix->add_option("outdir", out, "Folder receiving one clip folder per run")->required();

    int cols = 4, rows = 3;
    auto* preview = app.add_subcommand("preview", "Write a contact sheet PNG of a scenario");
    preview->add_option("scenario", scenario, "Scenario YAML file or name")->required();
    preview->add_option("out", out, "PNG file to write")->required();
    preview->add_option("--cols", cols, "Tiles across")->check(CLI::Range(1, 8));
    preview->add_option("--rows", rows, "Tiles down")->check(CLI::Range(1, 8));

    auto* rig = app.add_subcommand("rig", "Write the rig calibration (JSON or YAML by extension)");
    rig->add_option("--scenario", scenario, "Scenario whose rig to write (default rig otherwise)");
    rig->add_option("--resolution", resolution, "320x240, 640x480 or 1024x768 (default: the scenario's)");
    rig->add_option("out", out, "Calibration file to write")->required();

    CLI11_PARSE(app, argc, argv);
    if (render->parsed()) {
        return runRender(scenario, out, seed);
    }
    if (matrix->parsed()) {
        return runMatrix(seeds, out, threads, tables, list);
    }
    if (preview->parsed()) {
        return runPreview(scenario, out, cols, rows);
    }
    return runRig(scenario, resolution, out);
}
