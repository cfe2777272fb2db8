// The agent's answers to console configuration and recording requests.
#include "activelight/agent/agent.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace activelight::agent {

namespace {

void addError(proto::ConfigResult& result, const std::string& name, const std::string& message)
{
    proto::FieldError* e = result.add_errors();
    e->set_name(name);
    e->set_message(message);
}

bool isAgentKey(const std::string& name)
{
    return name.rfind("agent.", 0) == 0 || name.rfind("camera.", 0) == 0;
}

}  // namespace

proto::ConfigResult Agent::applyConfig(const proto::ConfigSet& request)
{
    proto::ConfigResult result;
    result.set_request_id(request.request_id());
    vision::ParamValues agentValues;
    vision::ParamValues detectorValues;
    std::set<std::string> seen;
    for (const proto::ParamValue& v : request.values()) {
        const auto value = fromProto(v);
        if (!seen.insert(v.name()).second) {
            addError(result, v.name(), "given more than once");
        } else if (!value) {
            addError(result, v.name(), "has no value");
        } else if (v.name().rfind("camera.", 0) == 0 && !capture_->supportsSettings()) {
            addError(result, v.name(), "camera settings cannot be changed for source '" + capture_->describe() + "'");
        } else {
            (isAgentKey(v.name()) ? agentValues : detectorValues)[v.name()] = *value;
        }
    }
    for (const auto& e : vision::validateParams(agentDescriptors(), agentValues)) {
        addError(result, e.name, e.message);
    }
    // Detector parameters are checked against the detector they will apply to.
    std::string newDetector;
    std::vector<vision::ParamDescriptor> detectorDescriptors = pipeline_->snapshot().descriptors;
    if (auto it = agentValues.find("agent.detector"); it != agentValues.end() && result.errors_size() == 0) {
        newDetector = vision::asString(it->second);
        auto probe = vision::createDetector(newDetector);
        if (!probe) {
            addError(result, "agent.detector", probe.error());
        } else {
            detectorDescriptors = (*probe)->describeParams();
        }
    }
    for (const auto& e : vision::validateParams(detectorDescriptors, detectorValues)) {
        addError(result, e.name, e.message);
    }
    if (result.errors_size() > 0) {
        result.set_ok(false);
        result.set_revision(configRevision_);
        return result;
    }
    // Everything is valid: apply all of it.
    vision::ParamValues normalized;
    for (const auto& [name, value] : detectorValues) {
        const auto d = std::find_if(detectorDescriptors.begin(), detectorDescriptors.end(),
                                    [&](const vision::ParamDescriptor& x) { return x.name == name; });
        normalized[name] = d != detectorDescriptors.end() ? vision::validateParam(*d, value).value() : value;
    }
    if (!newDetector.empty() || !normalized.empty()) {
        pipeline_->request(newDetector, normalized);
    }
    CameraSettings camera = camera_;
    for (const auto& [name, value] : agentValues) {
        if (name == "camera.resolution") {
            const std::string& res = vision::asString(value);
            camera.width = std::stoi(res.substr(0, res.find('x')));
            camera.height = std::stoi(res.substr(res.find('x') + 1));
        } else if (name == "camera.fps") {
            camera.fps = static_cast<double>(vision::asInt(value));
        } else if (name == "camera.compression") {
            camera.compression = static_cast<int>(vision::asInt(value));
        } else if (name == "camera.colour_level") {
            camera.colourLevel = static_cast<int>(vision::asInt(value));
        } else if (name == "agent.recalibrate" && vision::asBool(value)) {
            pipeline_->recalibrate();
        }
    }
    if (camera.width != camera_.width || camera.height != camera_.height || camera.fps != camera_.fps ||
        camera.compression != camera_.compression || camera.colourLevel != camera_.colourLevel) {
        camera_ = camera;
        (void)capture_->applySettings(camera);
    }
    ++configRevision_;
    result.set_ok(true);
    result.set_revision(configRevision_);
    spdlog::info("agent: configuration revision {} applied ({} values)", configRevision_, request.values_size());
    // The pipeline applies the change before its next frame; tell every console then.
    QTimer::singleShot(300, this, [this] {
        if (!shutDown_) {
            server_->broadcastConfigState(configState());
        }
    });
    return result;
}

proto::RecordState Agent::recordState() const
{
    const RecorderStateInfo info = recorder_->state();
    proto::RecordState state;
    state.set_recording(info.recording);
    state.set_clip_name(info.clipName);
    state.set_duration_s(info.durationS);
    state.set_frames(info.frames);
    state.set_error(info.error);
    return state;
}

proto::RecordState Agent::startRecording(const std::string& name)
{
    // video.avi has a constant rate: the measured one (files may differ from camera.fps).
    const double measured = capture_->measuredFps();
    const double fps = measured > 0.5 ? std::round(measured * 10.0) / 10.0 : camera_.fps;
    // meta.json carries the camera's settings where the agent sets them
    // (Axis compression c is JPEG quality 100 - c); else the defaults.
    const bool settable = capture_->supportsSettings();
    const int quality = settable ? std::clamp(100 - camera_.compression, 1, 100) : 70;
    Status s = recorder_->start(name, fps, quality, settable ? camera_.colourLevel : 100);
    proto::RecordState state = recordState();
    if (!s) {
        state.set_error(s.message());
    }
    return state;
}

proto::RecordState Agent::stopRecording()
{
    Status s = recorder_->stop();
    proto::RecordState state = recordState();
    if (!s) {
        state.set_error(s.message());
    }
    return state;
}

}  // namespace activelight::agent
