// Internal: the plumbing shared by the thesis' four detectors (parameters,
// recalibration on a live change, the segmented view), so each detector's
// .cpp holds only its method.
#pragma once

#include "activelight/vision/detector.h"
#include "detector_support.h"

#include <algorithm>
#include <span>
#include <vector>

namespace activelight::vision::detail {

// P must have members `segment` (SegmentationParams) and `common` (CommonParams).
template <typename P>
class ThesisDetector : public Detector {
public:
    std::vector<ParamDescriptor> describeParams() const override { return table().describe(); }
    ParamValues params() const override { return table().values(params_); }

    std::vector<ParamError> setParams(const ParamValues& values) override
    {
        const P previous = params_;
        auto errors = table().apply(params_, values);
        if (!errors.empty()) {
            return errors;
        }
        if (Status s = reconfigure(); !s) {
            // Keep a working detector: return to the previous parameters.
            params_ = previous;
            (void)reconfigure();
            return {{"segment.method", s.message()}};
        }
        return {};
    }

    Status calibrate(std::span<const cv::Mat> frames) override
    {
        if (Status s = checkFrames(frames, 1, name()); !s) {
            return s;
        }
        frames_.clear();
        for (const auto& f : frames) {
            frames_.push_back(f.clone());
        }
        return reconfigure();
    }

    bool calibrated() const override { return calibrated_; }
    cv::Mat lastSegmented(int maxWidth = 0) const override
    {
        cv::Mat reduced;
        const cv::Mat view = reduceToWidth(stage_.mask(), maxWidth, reduced);
        return view.data == reduced.data ? reduced : view.clone();
    }

    // The shared frame pipeline: segment inside the ROI, estimate the
    // vibration shift, let the detector decide, time every stage.
    Detection detect(const cv::Mat& frame) final
    {
        Stopwatch clock;
        Detection d;
        d.ready = usable(frame);
        if (!d.ready) {
            return d;
        }
        stage_.segment(frame);
        clock.lap(d, "segment");
        const cv::Point2f shift = stage_.shift();
        clock.lap(d, "shift");
        decide(frame, shift, clock, d);
        clock.lap(d, "decide");
        d.detectMs = clock.totalMs();
        return d;
    }

protected:
    ThesisDetector() { (void)stage_.configure(params_.segment, params_.common); }

    virtual const ParamTable<P>& table() const = 0;
    // Learns the detector's own reference once the stage is calibrated.
    virtual Status learn(std::span<const cv::Mat> frames) = 0;

    // The detector's own method on a segmented frame (stage_.mask()) whose
    // vibration shift is `shift`: fills obstacle, kind, regions, side, pose;
    // may lap `clock` for its own stages (the rest is timed as "decide").
    virtual void decide(const cv::Mat& frame, cv::Point2f shift, Stopwatch& clock,
                        Detection& d) = 0;

    // Applies persistence to this frame's worst deformation score (>= 1 is
    // deformed): sets d.obstacle and d.confidence; true when deformed.
    // `continues`: whether this frame's deformation lies where the previous
    // frame's did (detectors that locate it; false starts a new run).
    bool settle(Detection& d, double worst, bool continues = true)
    {
        const bool deformed = worst >= 1.0;
        d.obstacle = persistence_.update(deformed, params_.common.persistence, continues);
        d.confidence = static_cast<float>(deformed ? std::min(1.0, 0.5 + 0.25 * (worst - 1.0))
                                                   : 0.5 * worst);
        return deformed;
    }

    P params_;
    PatternStage stage_;
    Persistence persistence_;

private:
    bool usable(const cv::Mat& frame) const
    {
        return calibrated_ && !frame.empty() && frame.type() == CV_8UC3 &&
               frame.size() == stage_.frameSize();
    }

    // New parameters or new frames: rebuild the segmenter and relearn
    // everything from the stored reference frames.
    Status reconfigure()
    {
        calibrated_ = false;
        persistence_.reset();
        if (Status s = stage_.configure(params_.segment, params_.common); !s) {
            return s;
        }
        if (frames_.empty()) {
            return Status::ok();
        }
        const std::span<const cv::Mat> frames(frames_);
        if (Status s = stage_.calibrate(frames); !s) {
            return Status::error(name() + ": " + s.message());
        }
        if (Status s = learn(frames); !s) {
            return s;
        }
        calibrated_ = true;
        return Status::ok();
    }

    std::vector<cv::Mat> frames_;
    bool calibrated_ = false;
};

}  // namespace activelight::vision::detail
