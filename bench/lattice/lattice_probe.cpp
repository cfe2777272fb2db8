// Diagnostic replay of one clip through the lattice detector: per frame the
// label, the answer, how many dots were found/missing/hazard, the hazard dots'
// heights and the vibration shift; optionally an annotated PNG per frame. Last,
// the RMS height of the found dots on the labelled clear frames after
// calibration (on flat ground: the height noise).
#include "activelight/media/clip.h"
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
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
        cv::Scalar colour = d.dots.state[i] == vision::DotState::Found ? cv::Scalar(0, 255, 0)
                            : d.dots.state[i] == vision::DotState::Missing ? cv::Scalar(255, 0, 255)
                                                                           : cv::Scalar(255, 255, 0);
        if (!d.dots.hazard.empty() && d.dots.hazard[i]) {
            colour = cv::Scalar(0, 255, 255);
        }
        cv::drawMarker(big, r, cv::Scalar(255, 128, 0), cv::MARKER_CROSS, 4, 1);
        cv::circle(big, p, 2, colour, 1);
    }
    cv::imwrite(path, big);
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
        for (const auto& e : detector->setParams({{kv.substr(0, eq), v}})) {
            std::fprintf(stderr, "param %s: %s\n", e.name.c_str(), e.message.c_str());
        }
    }
    if (auto rig = vision::loadRigCalibration(clip + "/rig.json")) {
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
    const Status cal = detector->calibrate(std::span<const cv::Mat>(frames.data(), static_cast<size_t>(nc)));
    std::printf("calibration: %s\n", cal.isOk() ? "ok" : cal.message().c_str());
    if (!cal.isOk()) {
        return 2;
    }
    const auto* labels = (*reader)->labels();
    if (!pngDir.empty()) {
        std::filesystem::create_directories(pngDir);
    }
    double clearSquares = 0.0;
    long clearDots = 0;
    int clearFrames = 0;
    bool metric = false;
    for (size_t k = 0; k < frames.size(); ++k) {
        const vision::Detection d = detector->detect(frames[k]);
        if (labels && k < labels->size() && !(*labels)[k].obstacle && k >= static_cast<size_t>(nc)) {
            ++clearFrames;
            metric = d.dots.metric;
            for (size_t i = 0; i < d.dots.state.size(); ++i) {
                if (d.dots.state[i] == vision::DotState::Found) {
                    clearSquares += static_cast<double>(d.dots.height[i]) * d.dots.height[i];
                    ++clearDots;
                }
            }
        }
        int found = 0, missing = 0, interp = 0, hazard = 0;
        std::string hz;
        for (size_t i = 0; i < d.dots.state.size(); ++i) {
            found += d.dots.state[i] == vision::DotState::Found;
            missing += d.dots.state[i] == vision::DotState::Missing;
            interp += d.dots.state[i] == vision::DotState::Interpolated;
            if (!d.dots.hazard.empty() && d.dots.hazard[i]) {
                ++hazard;
                char buf[64];
                std::snprintf(buf, sizeof buf, " r%zuc%zu%c%.3f", i / 20, i % 20,
                              d.dots.state[i] == vision::DotState::Missing ? 'M' : '=', d.dots.height[i]);
                hz += buf;
            }
        }
        const bool truth = labels && k < labels->size() && (*labels)[k].obstacle;
        if (k == 0) {
            std::printf("grid %dx%d\n", d.dots.rows, d.dots.cols);
        }
        std::printf("%3zu L%d D%d %-8s found %3d miss %3d int %2d shift %6.2f %6.2f dist %5.2f %6.3fms |%s\n", k,
                    truth ? 1 : 0, d.obstacle ? 1 : 0, vision::toString(d.kind), found, missing, interp,
                    d.pose.shift.x, d.pose.shift.y, d.distanceM.value_or(-1.0F), d.detectMs, hz.c_str());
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
    return 0;
}
