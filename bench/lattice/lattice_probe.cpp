// Diagnostic replay of one clip through the lattice detector: per frame the
// label, the answer, how many dots were found/missing/hazard, the hazard dots'
// heights and the vibration shift; optionally an annotated PNG per frame. Last,
// the RMS height of the found dots on the labelled clear frames after
// calibration (on flat ground: the height noise). With LATTICE_PROBE_TRUTH=1
// the clip's scenario.yaml is rendered again and every found dot of those
// frames is checked against the simulator's beams: per quarter of the rows,
// how many lie on their own beam's spot and the height RMS of those on it and
// of those off it (a wrong spot, not centroid noise), and how many frames
// were matched as a whole a row or column off (a lattice alias). With
// LATTICE_PROBE_REFS=1 only the calibration runs (with the key=value
// settings given), and its reference lattice
// is set against the simulator's beams (checkReferences).
#include "activelight/media/clip.h"
#include "activelight/sim/renderer.h"
#include "activelight/sim/scenario.h"
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"
#include "activelight/vision/params.h"
#include "lattice_pipeline.h"
#include "lattice_settings.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <utility>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace activelight;

namespace {

void annotate(const cv::Mat& frame, const vision::Detection& d, const std::string& path)
{
    cv::Mat big;
    cv::resize(frame, big, cv::Size(), 3.0, 3.0, cv::INTER_NEAREST);
    for (size_t i = 0; i < d.dots.state.size(); ++i) {
        const cv::Point p(cvRound(3 * d.dots.measured[i].x + 1), cvRound(3 * d.dots.measured[i].y + 1));
        const cv::Point r(cvRound(3 * (d.dots.reference[i].x + d.pose.shift.x) + 1),
                          cvRound(3 * (d.dots.reference[i].y + d.pose.shift.y) + 1));
        cv::Scalar colour = d.dots.state[i] == vision::DotState::Found     ? cv::Scalar(0, 255, 0)
                            : d.dots.state[i] == vision::DotState::Missing ? cv::Scalar(255, 0, 255)
                            : d.dots.state[i] == vision::DotState::Weak    ? cv::Scalar(0, 128, 255)
                                                                           : cv::Scalar(255, 255, 0);
        if (!d.dots.hazard.empty() && d.dots.hazard[i]) {
            colour = cv::Scalar(0, 255, 255);
        }
        cv::drawMarker(big, r, cv::Scalar(255, 128, 0), cv::MARKER_CROSS, 4, 1);
        cv::circle(big, p, 2, colour, 1);
    }
    cv::imwrite(path, big);
}

// Matched dots (found or weak) of the clear frames against the
// simulator's beams.
class TruthCheck {
public:
    static std::optional<TruthCheck> open(const std::string& clip)
    {
        auto scenario = sim::loadScenario(clip + "/scenario.yaml");
        if (!scenario) {
            std::fprintf(stderr, "truth: %s\n", scenario.status().message().c_str());
            return std::nullopt;
        }
        return TruthCheck(*scenario);
    }

    // Frame k of the clip (frames come in order); `clear` = counted.
    void add(const vision::Detection& d, bool clear)
    {
        sim::RenderedFrame frame;
        if (!sequence_.next(frame) || !clear || d.dots.rows * d.dots.cols != static_cast<int>(frame.beams.size())) {
            return;
        }
        const int rows = d.dots.rows;
        const int cols = d.dots.cols;
        auto beam = [&](int r, int c) -> const sim::BeamSample& {
            return frame.beams[static_cast<size_t>(r * cols + c)];
        };
        // The frame's alias: the most common row/column offset from each
        // found dot to the nearest visible beam within 3 px.
        std::map<std::pair<int, int>, int> offsets;
        const auto matched = [&](int i) {
            const vision::DotState s = d.dots.state[static_cast<size_t>(i)];
            return s == vision::DotState::Found || s == vision::DotState::Weak;
        };
        for (int i = 0; i < rows * cols; ++i) {
            if (!matched(i)) {
                continue;
            }
            const cv::Point2f m = d.dots.measured[static_cast<size_t>(i)];
            double best = 9.0;
            std::pair<int, int> at{0, 0};
            bool any = false;
            for (int b = 0; b < rows * cols; ++b) {
                const sim::BeamSample& s = frame.beams[static_cast<size_t>(b)];
                const double dd = s.visible ? std::pow(s.pixel.x - m.x, 2) + std::pow(s.pixel.y - m.y, 2) : 1e9;
                if (dd < best) {
                    best = dd;
                    at = {b / cols - i / cols, b % cols - i % cols};
                    any = true;
                }
            }
            if (any) {
                ++offsets[at];
            }
        }
        std::pair<int, int> alias{0, 0};
        int most = 0;
        for (const auto& [o, k] : offsets) {
            if (k > most) {
                most = k;
                alias = o;
            }
        }
        const bool aliased = alias != std::pair<int, int>{0, 0};
        ++frames_;
        aliased_ += aliased ? 1 : 0;
        for (int i = 0; i < rows * cols; ++i) {
            if (!matched(i)) {
                continue;
            }
            const bool weak = d.dots.state[static_cast<size_t>(i)] == vision::DotState::Weak;
            const int r = i / cols;
            const int c = i % cols;
            Band& band = bands_[static_cast<size_t>(std::min(3, 4 * r / rows))];
            const double h = d.dots.height[static_cast<size_t>(i)];
            if (aliased) {
                (weak ? band.weakAliased : band.aliased).add(h);
                continue;
            }
            const sim::BeamSample& own = beam(r, c);
            // On its spot: within a third of the row spacing of its own beam
            // (the calibration's gate for a dot's reference).
            const sim::BeamSample& other = beam(r + 1 < rows ? r + 1 : r - 1, c);
            const double gap = std::hypot(other.pixel.x - own.pixel.x, other.pixel.y - own.pixel.y);
            const cv::Point2f m = d.dots.measured[static_cast<size_t>(i)];
            const bool onSpot = own.visible && other.visible &&
                                std::hypot(m.x - own.pixel.x, m.y - own.pixel.y) <= std::max(1.0, 0.35 * gap);
            if (weak) {
                (onSpot ? band.weakOnSpot : band.weakOffSpot).add(h);
            } else {
                (onSpot ? band.onSpot : band.offSpot).add(h);
            }
        }
        rows_ = rows;
    }

    void print(const char* unit) const
    {
        std::printf("truth: %d clear frames, %d matched as a whole a row or column off (lattice alias)\n", frames_,
                    aliased_);
        for (size_t b = 0; b < bands_.size(); ++b) {
            const Band& band = bands_[b];
            const long other = band.onSpot.n + band.offSpot.n;
            std::printf("truth rows %2d-%2d: %5ld found in the other frames, %5.1f %% on their own beam's spot, height RMS "
                        "%.4f on it, %.4f off it, %.4f all; in alias frames %.4f over %ld %s\n",
                        static_cast<int>(b) * rows_ / 4, (static_cast<int>(b) + 1) * rows_ / 4 - 1, other,
                        other > 0 ? 100.0 * static_cast<double>(band.onSpot.n) / static_cast<double>(other) : 0.0,
                        band.onSpot.rms(), band.offSpot.rms(), Sum::merged(band.onSpot, band.offSpot).rms(),
                        band.aliased.rms(), band.aliased.n, unit);
        }
        // Weak matches (matched, no height): how many lay on their own spot.
        for (size_t b = 0; b < bands_.size(); ++b) {
            const Band& band = bands_[b];
            const long weak = band.weakOnSpot.n + band.weakOffSpot.n;
            const long all = weak + band.onSpot.n + band.offSpot.n;
            std::printf("truth rows %2d-%2d weak: %5ld of %5ld matched (%5.1f %%), %5ld on their own beam's spot, %5ld off "
                        "it (height RMS %.4f on, %.4f off); in alias frames %ld\n",
                        static_cast<int>(b) * rows_ / 4, (static_cast<int>(b) + 1) * rows_ / 4 - 1, weak, all,
                        all > 0 ? 100.0 * static_cast<double>(weak) / static_cast<double>(all) : 0.0, band.weakOnSpot.n,
                        band.weakOffSpot.n, band.weakOnSpot.rms(), band.weakOffSpot.rms(), band.weakAliased.n);
        }
    }

private:
    explicit TruthCheck(const sim::Scenario& scenario) : sequence_(scenario) {}

    struct Sum {
        double sq = 0.0;
        long n = 0;
        void add(double h)
        {
            sq += h * h;
            ++n;
        }
        double rms() const { return n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0; }
        static Sum merged(const Sum& a, const Sum& b) { return Sum{a.sq + b.sq, a.n + b.n}; }
    };
    struct Band {
        Sum onSpot;
        Sum offSpot;
        Sum aliased;
        Sum weakOnSpot;
        Sum weakOffSpot;
        Sum weakAliased;
    };

    sim::FrameSequence sequence_;
    std::array<Band, 4> bands_{};
    int frames_ = 0;
    int aliased_ = 0;
    int rows_ = 4;
};


struct TruthBeams {
    std::vector<cv::Point2d> mean;  // per beam: mean image position over the calibration frames
    std::vector<int> seen;          // frames it was visible in
};

// The per-dot grid and one line describing `model`'s references against
// the beams.
void describeReferences(const vision::LatticeModel& model, const TruthBeams& t)
{
    const int rows = model.rows;
    const int cols = model.cols;
    if (static_cast<size_t>(rows * cols) != t.mean.size() || model.dots.size() != t.mean.size()) {
        std::printf("refs: lattice %dx%d, the rig has %zu beams\n", rows, cols, t.mean.size());
        return;
    }
    std::vector<std::map<int, int>> colOffsets(static_cast<size_t>(cols));
    int valid = 0, right = 0, between = 0, colOff = 0;
    std::vector<std::string> lines(static_cast<size_t>(rows));
    for (int i = 0; i < rows * cols; ++i) {
        const vision::DotModel& dot = model.dots[static_cast<size_t>(i)];
        const int r = i / cols;
        const int c = i % cols;
        const int nb = (r + 1 < rows ? r + 1 : r - 1) * cols + c;
        const double gap = cv::norm(t.mean[static_cast<size_t>(nb)] - t.mean[static_cast<size_t>(i)]);
        double best = 1e18;
        int at = -1;
        for (int b = 0; b < rows * cols; ++b) {
            if (t.seen[static_cast<size_t>(b)] == 0) {
                continue;
            }
            const cv::Point2d d = t.mean[static_cast<size_t>(b)] - cv::Point2d(dot.ref);
            if (d.dot(d) < best) {
                best = d.dot(d);
                at = b;
            }
        }
        char mark = '?';
        int dr = 0;
        bool onBeam = false;
        if (at >= 0 && std::sqrt(best) <= 0.35 * gap) {
            dr = at / cols - r;
            if (at % cols != c) {
                mark = '|';
            } else {
                onBeam = true;
                mark = dr == 0 ? '.' : static_cast<char>(dr > 0 ? '0' + std::min(dr, 9) : 'A' + std::min(-dr, 9) - 1);
            }
        }
        if (dot.valid) {
            ++valid;
            right += mark == '.';
            between += mark == '?';
            colOff += mark == '|';
            if (onBeam) {
                ++colOffsets[static_cast<size_t>(c)][dr];
            }
        } else {
            mark = mark == '.' ? ',' : '~';
        }
        lines[static_cast<size_t>(r)] += mark;
    }
    std::printf("refs grid (row %d at the top = far; valid dots: . own beam, 1-9 that many rows farther, A-I "
                "nearer, ? between beams, | another column; not valid: , own beam, ~ other)\n",
                rows - 1);
    for (int r = rows - 1; r >= 0; --r) {
        std::printf("refs r%2d %s\n", r, lines[static_cast<size_t>(r)].c_str());
    }
    std::vector<int> mode(static_cast<size_t>(cols), 0);
    std::string modes;
    for (int c = 0; c < cols; ++c) {
        int most = 0;
        for (const auto& [o, n] : colOffsets[static_cast<size_t>(c)]) {
            if (n > most) {
                most = n;
                mode[static_cast<size_t>(c)] = o;
            }
        }
        modes += " " + std::to_string(mode[static_cast<size_t>(c)]);
    }
    int offCols = 0, firstOff = -1, lastOff = -1, longestStair = 1, stair = 1;
    bool allSame = true;
    for (int c = 0; c < cols; ++c) {
        const int m = mode[static_cast<size_t>(c)];
        allSame = allSame && m == mode[0];
        if (m != 0) {
            ++offCols;
            firstOff = firstOff < 0 ? c : firstOff;
            lastOff = c;
        }
        if (c > 0) {
            const int step = m - mode[static_cast<size_t>(c - 1)];
            stair = (step == 1 || step == -1) && m != 0 ? stair + 1 : 1;
            longestStair = std::max(longestStair, stair);
        }
    }
    const int wrong = valid - right;
    const std::string kind = offCols == 0 ? "none"
                             : allSame ? "whole"
                             : longestStair >= 3 ? "shear"
                             : lastOff - firstOff + 1 == offCols && (firstOff == 0 || lastOff == cols - 1) ? "block"
                                                                                                       : "mixed";
    std::printf("refs: %s; %d valid dots, %d on their own beam, %d another row's, %d between beams, %d another "
                "column's; column row offsets%s\n",
                kind.c_str(), valid, right, wrong - between - colOff, between, colOff, modes.c_str());
}

// LATTICE_PROBE_REFS=1: the calibrated reference lattice against the
// simulator's beams (the clip is not replayed). Each dot's reference (zero
// motion = the mean calibration pose) against every beam's mean image
// position over the calibration frames: per dot the row offset to the beam
// it lies on (within 0.35 row gaps), per column the most common offset of
// its valid dots, and the kind: none (every column on its own beams), whole
// (every column the same offset), shear (column offsets changing by one row
// per column over three or more columns), block (a run of columns at one
// edge off), mixed.
int checkReferences(const std::string& clip, std::span<const cv::Mat> calibration,
                    const vision::RigCalibration* rig, const vision::ParamValues& overrides)
{
    auto scenario = sim::loadScenario(clip + "/scenario.yaml");
    if (!scenario) {
        std::fprintf(stderr, "truth: %s\n", scenario.status().message().c_str());
        return 1;
    }
    sim::FrameSequence sequence(*scenario);
    sim::RenderedFrame frame;
    TruthBeams t;
    for (size_t k = 0; k < calibration.size() && sequence.next(frame); ++k) {
        t.mean.resize(frame.beams.size());
        t.seen.resize(frame.beams.size());
        for (size_t b = 0; b < frame.beams.size(); ++b) {
            if (frame.beams[b].visible) {
                t.mean[b] += frame.beams[b].pixel;
                ++t.seen[b];
            }
        }
    }
    for (size_t b = 0; b < t.mean.size(); ++b) {
        t.mean[b] /= std::max(1, t.seen[b]);
    }
    vision::ParamValues values = vision::defaultValues(vision::latticeDescriptors());
    for (const auto& [name, value] : overrides) {
        values[name] = value;
    }
    const vision::LatticeSettings settings = vision::parseLatticeSettings(values);
    const vision::CalibrationInput input{calibration, settings, rig};
    auto result = vision::calibrateLattice(input);
    if (!result) {
        std::printf("refs: calibration fails\n");
        return 2;
    }
    if (result->model.weak) {
        std::printf("refs: weak pattern (references are the rig's beams placed on the frames)\n");
        return 0;
    }
    describeReferences(result->model, t);
    return 0;
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: lattice_probe CLIP [PNG_DIR] [key=value ...]\n");
        return 1;
    }
    const std::string clip = argv[1];
    const std::string pngDir = argc > 2 && std::string(argv[2]) != "-" ? argv[2] : "";
    auto reader = media::ClipReader::open(clip);
    if (!reader) {
        std::fprintf(stderr, "%s\n", reader.status().message().c_str());
        return 1;
    }
    auto detector = vision::createDetector("lattice").value();
    vision::ParamValues overrides;
    for (int a = 3; a < argc; ++a) {
        const std::string kv = argv[a];
        const auto eq = kv.find('=');
        const std::string value = kv.substr(eq + 1);
        vision::ParamValue v;
        if (value == "true" || value == "false") {
            v = value == "true";
        } else {
            try {
                v = std::stod(value);
            } catch (...) {
                v = value;
            }
        }
        overrides[kv.substr(0, eq)] = v;
        for (const auto& e : detector->setParams({{kv.substr(0, eq), v}})) {
            std::fprintf(stderr, "param %s: %s\n", e.name.c_str(), e.message.c_str());
        }
    }
    std::optional<vision::RigCalibration> rigCalibration;
    if (auto rig = vision::loadRigCalibration(clip + "/rig.json")) {
        rigCalibration = *rig;
        if (auto s = detector->setRigCalibration(*rig); !s) {
            std::fprintf(stderr, "rig: %s\n", s.message().c_str());
        }
    }
    std::vector<cv::Mat> frames;
    cv::Mat f;
    for (auto more = (*reader)->next(f); more && *more; more = (*reader)->next(f)) {
        frames.push_back(f.clone());
    }
    const int nc = (*reader)->meta().calibrationFrames;
    if (const char* r = std::getenv("LATTICE_PROBE_REFS"); r != nullptr && std::string(r) == "1") {
        return checkReferences(clip, std::span<const cv::Mat>(frames.data(), static_cast<size_t>(nc)),
                               rigCalibration ? &*rigCalibration : nullptr, overrides);
    }
    const Status cal = detector->calibrate(std::span<const cv::Mat>(frames.data(), static_cast<size_t>(nc)));
    std::printf("calibration: %s\n", cal.isOk() ? "ok" : cal.message().c_str());
    if (cal.isOk()) {
        const vision::CalibrationInfo info = detector->calibrationInfo();
        std::printf("calibration mode: %s%s, %d valid / %d reliable of %d dots: %s\n",
                    std::string(vision::calibrationModeName(info.mode)).c_str(),
                    vision::degradedCalibration(info.mode) ? " (degraded)" : "", info.validDots, info.reliableDots,
                    info.patternDots, info.summary.c_str());
    }
    if (!cal.isOk()) {
        return 2;
    }
    const auto* labels = (*reader)->labels();
    if (!pngDir.empty()) {
        std::filesystem::create_directories(pngDir);
    }
    std::optional<TruthCheck> truth;
    if (const char* t = std::getenv("LATTICE_PROBE_TRUTH"); t != nullptr && std::string(t) == "1") {
        truth = TruthCheck::open(clip);
        if (!truth) {
            return 1;
        }
    }
    double clearSquares = 0.0;
    long clearDots = 0;
    int clearFrames = 0;
    bool metric = false;
    for (size_t k = 0; k < frames.size(); ++k) {
        const vision::Detection d = detector->detect(frames[k]);
        const bool clear = labels && k < labels->size() && !(*labels)[k].obstacle && k >= static_cast<size_t>(nc);
        if (truth) {
            truth->add(d, clear);
        }
        if (clear) {
            ++clearFrames;
            metric = d.dots.metric;
            for (size_t i = 0; i < d.dots.state.size(); ++i) {
                if (d.dots.state[i] == vision::DotState::Found) {
                    clearSquares += static_cast<double>(d.dots.height[i]) * d.dots.height[i];
                    ++clearDots;
                }
            }
        }
        int found = 0, missing = 0, interp = 0, weak = 0, hazard = 0;
        std::string hz;
        for (size_t i = 0; i < d.dots.state.size(); ++i) {
            found += d.dots.state[i] == vision::DotState::Found;
            missing += d.dots.state[i] == vision::DotState::Missing;
            interp += d.dots.state[i] == vision::DotState::Interpolated;
            weak += d.dots.state[i] == vision::DotState::Weak;
            if (!d.dots.hazard.empty() && d.dots.hazard[i]) {
                ++hazard;
                char buf[64];
                std::snprintf(buf, sizeof buf, " r%zuc%zu%c%.3f", i / 20, i % 20,
                              d.dots.state[i] == vision::DotState::Missing ? 'M'
                              : d.dots.state[i] == vision::DotState::Weak  ? 'w'
                                                                           : '=',
                              d.dots.height[i]);
                hz += buf;
            }
        }
        const bool truth = labels && k < labels->size() && (*labels)[k].obstacle;
        if (k == 0) {
            std::printf("grid %dx%d\n", d.dots.rows, d.dots.cols);
        }
        std::printf("%3zu L%d D%d %-8s found %3d miss %3d int %2d weak %3d shift %6.2f %6.2f dist %5.2f %6.3fms %s |%s\n",
                    k, truth ? 1 : 0, d.obstacle ? 1 : 0, vision::toString(d.kind), found, missing, interp, weak,
                    d.pose.shift.x, d.pose.shift.y, d.distanceM.value_or(-1.0F), d.detectMs,
                    d.rule.empty() ? "-" : d.rule.c_str(), hz.c_str());
        if (const char* dump = std::getenv("LATTICE_PROBE_DOTS")) {
            static FILE* out = std::fopen(dump, "w");
            for (size_t i = 0; i < d.dots.state.size() && out; ++i) {
                std::fprintf(out, "%zu,%zu,%d,%.4f,%.3f,%.3f,%.3f,%.3f\n", k, i, static_cast<int>(d.dots.state[i]),
                             d.dots.height[i], d.dots.measured[i].x, d.dots.measured[i].y,
                             d.dots.reference[i].x + d.pose.shift.x, d.dots.reference[i].y + d.pose.shift.y);
            }
        }
        if (!pngDir.empty()) {
            annotate(frames[k], d, pngDir + "/f" + std::to_string(k) + ".png");
        }
    }
    if (clearDots > 0) {
        std::printf("clear frames %d: height RMS %.4f %s over %ld found dots (%.1f per frame)\n", clearFrames,
                    std::sqrt(clearSquares / static_cast<double>(clearDots)), metric ? "m" : "(normalised)", clearDots,
                    static_cast<double>(clearDots) / clearFrames);
    } else {
        std::printf("clear frames %d: no found dots\n", clearFrames);
    }
    if (truth) {
        truth->print(metric ? "m" : "(normalised)");
    }
    return 0;
}
