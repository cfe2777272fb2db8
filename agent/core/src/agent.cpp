// The agent's wiring: event handling in the Qt thread.
#include "activelight/agent/agent.h"

#include "capture_sources.h"

#include <spdlog/spdlog.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

namespace activelight::agent {

namespace {

// The supervisor's evaluation period while the drive output is non-zero, and
// the longest one while it is zero (see Agent::tickPeriodMs).
constexpr int kTickMs = 20;
constexpr int kIdleTickMaxMs = 50;
// A heartbeat is due this much before its period is over, so a tick that
// fires on the period boundary never postpones it to the next tick.
constexpr std::int64_t kSendEarlyUs = 5'000;
constexpr std::int64_t kReasonStatusMinUs = 100'000;
constexpr std::int64_t kTelemetryBroadcastMinUs = 100'000;

proto::StopReason toProto(StopReason reason)
{
    switch (reason) {
        case StopReason::NoController:
            return proto::STOP_REASON_NO_CONTROLLER;
        case StopReason::Deadman:
            return proto::STOP_REASON_DEADMAN;
        case StopReason::CameraLost:
            return proto::STOP_REASON_CAMERA_LOST;
        case StopReason::LinkDown:
            return proto::STOP_REASON_LINK_DOWN;
        case StopReason::Obstacle:
            return proto::STOP_REASON_OBSTACLE;
        case StopReason::Estop:
            return proto::STOP_REASON_ESTOP;
        case StopReason::OperatorStop:
            return proto::STOP_REASON_OPERATOR_STOP;
        case StopReason::AwaitingCommand:
            return proto::STOP_REASON_AWAITING_COMMAND;
        case StopReason::DetectorNotReady:
            return proto::STOP_REASON_DETECTOR_NOT_READY;
        case StopReason::Shutdown:
            return proto::STOP_REASON_SHUTDOWN;
        case StopReason::C167Watchdog:
            return proto::STOP_REASON_C167_WATCHDOG;
        case StopReason::AgentStalled:
            return proto::STOP_REASON_AGENT_STALLED;
    }
    return proto::STOP_REASON_UNSPECIFIED;
}

proto::LinkState toProto(merlin::LinkState state)
{
    switch (state) {
        case merlin::LinkState::Up:
            return proto::LINK_STATE_UP;
        case merlin::LinkState::Connecting:
            return proto::LINK_STATE_CONNECTING;
        case merlin::LinkState::Down:
            break;
    }
    return proto::LINK_STATE_DOWN;
}

double processCpuSeconds()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const auto seconds = [](const timeval& tv) { return static_cast<double>(tv.tv_sec) + tv.tv_usec * 1e-6; };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

std::uint64_t residentBytes()
{
    std::ifstream statm("/proc/self/statm");
    std::uint64_t size = 0;
    std::uint64_t resident = 0;
    statm >> size >> resident;
    return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

const std::vector<std::string>& resolutions()
{
    static const std::vector<std::string> kResolutions{"320x240", "640x480", "1024x768"};
    return kResolutions;
}

vision::ParamDescriptor intParam(const std::string& name, const std::string& label, double lo, double hi,
                                 std::int64_t def, const std::string& unit, const std::string& help)
{
    vision::ParamDescriptor d;
    d.name = name;
    d.group = "Camera";
    d.label = label;
    d.type = vision::ParamType::Int;
    d.min = lo;
    d.max = hi;
    d.step = 1;
    d.unit = unit;
    d.defaultValue = def;
    d.help = help;
    return d;
}

}  // namespace

Agent::Agent(AgentConfig config, QObject* parent)
    : QObject(parent), config_(std::move(config)), supervisor_(config_.safety, clock_)
{
    camera_ = {config_.camera.width, config_.camera.height, config_.camera.fps, config_.camera.compression,
               config_.camera.colourLevel};
    connect(&tickTimer_, &QTimer::timeout, this, &Agent::tick);
    connect(&statusTimer_, &QTimer::timeout, this, &Agent::sendStatus);
    tickTimer_.setTimerType(Qt::PreciseTimer);
}

Agent::~Agent() { shutdown(); }

Status Agent::start()
{
    server_ = std::make_unique<ConsoleServer>(config_.server, config_.roverName, *this);
    if (Status s = server_->listen(); !s) {
        return s;
    }
    auto source = createFrameSource(config_.camera, &motion_);
    if (!source) {
        return source.status();
    }
    capture_ = std::make_unique<CaptureThread>(config_.camera, std::move(*source), frames_);
    recorder_ = std::make_unique<Recorder>(config_.recorder.dir, config_.detector.calibrationFrames,
                                           capture_->describe());
    pipeline_ = std::make_unique<Pipeline>(config_.detector, frames_, [this] {
        // A member function, not a lambda: the queued call then carries no
        // captures that the main thread reads from memory the pipeline
        // thread wrote (ThreadSanitizer cannot see Qt's event-queue lock).
        QMetaObject::invokeMethod(this, &Agent::onPipelineResult, Qt::QueuedConnection);
    });
    pipeline_->setRecorder(recorder_.get());
    pipeline_->setLossless(config_.camera.asFastAsPossible);
    link_ = std::make_unique<merlin::MerlinLink>(config_.merlin, clock_);
    connect(link_.get(), &merlin::MerlinLink::telemetryReceived, this, &Agent::onTelemetry);
    connect(link_.get(), &merlin::MerlinLink::stateChanged, this, [this] { evaluateAndSend(true); });
    pipeline_->start();
    capture_->start();
    link_->start();
    tickTimer_.start(kTickMs);
    statusTimer_.start(config_.server.statusPeriodMs);
    lastCpuS_ = processCpuSeconds();
    lastCpuWallUs_ = steadyNowUs();
    spdlog::info("agent: listening on {}:{} (auth {}), camera {}, detector {}, serial {}",
                 config_.server.listenHost, server_->port(), config_.server.authRequired ? "hmac" : "none",
                 capture_->describe(), config_.detector.name,
                 config_.merlin.device.empty() ? "(none)" : config_.merlin.device);
    return Status::ok();
}

void Agent::shutdown()
{
    if (shutDown_) {
        return;
    }
    shutDown_ = true;
    tickTimer_.stop();
    statusTimer_.stop();
    supervisor_.shutdown();
    if (link_) {
        const DriveOutput out = supervisor_.evaluate();
        link_->sendOutput(out.speedMps, out.steeringRad);
        link_->flush(200);
    }
    if (server_) {
        sendStatus();
    }
    if (capture_) {
        capture_->stop();
    }
    frames_.close();
    if (pipeline_) {
        pipeline_->results().close();
        pipeline_->stop();
        pipeline_->setRecorder(nullptr);
    }
    if (recorder_ && recorder_->state().recording) {
        (void)recorder_->stop();
    }
    spdlog::info("agent: stopped, drive zeroed");
}

void Agent::tick()
{
    supervisor_.onFrame(capture_->stats().lastFrameSteadyUs.load());
    supervisor_.setLinkUp(link_->state() == merlin::LinkState::Up);
    evaluateAndSend(false);
    pipeline_->setWatched(server_->connections() > 0);
    // A finite source ended: finish once every frame was processed and handled.
    if (capture_->finished() && !finishing_ && frames_.waitEmpty(std::chrono::milliseconds(0)) &&
        pipeline_->framesProcessed() + frames_.dropped() >= frames_.puts() &&
        pipeline_->results().waitEmpty(std::chrono::milliseconds(0))) {
        finishing_ = true;
        QTimer::singleShot(0, this, [this] { emit sourceFinished(); });
    }
}

void Agent::evaluateAndSend(bool force)
{
    if (shutDown_) {
        return;
    }
    const std::uint64_t stallsBefore = supervisor_.stalls();
    const DriveOutput out = supervisor_.evaluate();
    if (supervisor_.stalls() != stallsBefore) {
        spdlog::warn("supervisor: the agent was not scheduled for {} ms (safety.stall_stop_ms {}): the C167's "
                     "watchdog may have tripped, so the drive stays zero until a fresh command",
                     supervisor_.lastStallMs(), config_.safety.stallStopMs);
    }
    const std::int64_t now = clock_.nowUs();
    const bool changed = out.speedMps != lastOutput_.speedMps || out.steeringRad != lastOutput_.steeringRad;
    const std::int64_t periodUs = 1'000'000 / config_.merlin.sendRateHz;
    if (force || changed || now - lastSendUs_ >= periodUs - kSendEarlyUs) {
        link_->sendOutput(out.speedMps, out.steeringRad);
        lastSendUs_ = now;
    }
    if (changed && out.isZero()) {
        std::string reasons;
        for (StopReason r : out.reasons) {
            reasons += (reasons.empty() ? "" : ",") + std::string(toString(r));
        }
        spdlog::info("supervisor: drive zeroed ({})", reasons);
    }
    const bool reasonsChanged = out.reasons != lastOutput_.reasons || out.estopLatched != lastOutput_.estopLatched;
    lastOutput_ = out;
    if (const int period = tickPeriodMs(out); tickTimer_.isActive() && tickTimer_.interval() != period) {
        tickTimer_.start(period);
    }
    if (reasonsChanged && now - lastReasonStatusUs_ >= kReasonStatusMinUs) {
        lastReasonStatusUs_ = now;
        sendStatus();
    }
}

int Agent::tickPeriodMs(const DriveOutput& out) const
{
    // While the output is zero no stop deadline is pending (every timeout can
    // only keep it zero, and a Drive is evaluated as it arrives), so the
    // supervisor runs at the heartbeat period, at most a third of the stall
    // limit so that a frozen agent is still recognised.
    if (!out.isZero()) {
        return kTickMs;
    }
    const int heartbeatMs = 1000 / config_.merlin.sendRateHz;
    return std::clamp(std::min(heartbeatMs, supervisor_.params().stallStopMs / 3), kTickMs, kIdleTickMaxMs);
}

void Agent::onPipelineResult()
{
    pipeline_->consumeNotification();
    auto result = pipeline_->results().tryTake();
    if (!result || shutDown_) {
        return;
    }
    const proto::Detection& d = result->bundle.detection();
    supervisor_.onDetection(d.ready(), d.obstacle());
    // An obstacle stops the rover within this frame, before the bundle is sent.
    evaluateAndSend(false);
    if (config_.headlessPrint) {
        printDetection(result->bundle);
    }
    server_->broadcastBundle(std::move(result->bundle));
}

void Agent::printDetection(const proto::FrameBundle& bundle) const
{
    const proto::Detection& d = bundle.detection();
    const char* kind = d.kind() == proto::OBSTACLE_KIND_POSITIVE   ? "positive"
                       : d.kind() == proto::OBSTACLE_KIND_NEGATIVE ? "negative"
                                                                   : "none";
    std::printf("frame=%llu capture_us=%llu detector=%s ready=%d obstacle=%d kind=%s confidence=%.2f "
                "distance_m=%s side=%s detect_ms=%.2f\n",
                static_cast<unsigned long long>(bundle.frame_index()),
                static_cast<unsigned long long>(bundle.capture_time_us()), d.detector().c_str(),
                d.ready() ? 1 : 0, d.obstacle() ? 1 : 0, kind, static_cast<double>(d.confidence()),
                d.has_distance() ? std::to_string(d.distance_m()).c_str() : "-",
                d.side().empty() ? "-" : d.side().c_str(), d.detect_ms());
    std::fflush(stdout);
}

void Agent::onTelemetry(const merlin::Telemetry& t)
{
    motion_.set(t.wheelSpeedMps, t.steeringRad);
    supervisor_.onUltrasonic(t.ultrasonicM);
    if (supervisor_.onC167WatchdogTrips(t.watchdogTrips)) {
        spdlog::warn("supervisor: the C167's watchdog tripped (trip {}): the drive stays zero until a fresh command",
                     t.watchdogTrips);
    }
    supervisor_.setLinkUp(link_->state() == merlin::LinkState::Up);
    evaluateAndSend(false);
    const std::int64_t now = clock_.nowUs();
    if (now - lastTelemetryBroadcastUs_ < kTelemetryBroadcastMinUs) {
        return;
    }
    lastTelemetryBroadcastUs_ = now;
    proto::RoverTelemetry msg;
    msg.set_agent_time_us(static_cast<std::uint64_t>(systemNowUs()));
    msg.set_wheel_speed_mps(t.wheelSpeedMps);
    msg.set_steering_rad(t.steeringRad);
    msg.set_odometry_m(t.odometryM);
    msg.set_heading_rad(t.headingRad);
    msg.set_battery_v(t.batteryV);
    for (double r : t.ultrasonicM) {
        msg.add_ultrasonic_m(r);
    }
    msg.set_motors_enabled(t.motorsEnabled);
    msg.set_c167_watchdog_trips(t.watchdogTrips);
    server_->broadcastTelemetry(msg);
}

void Agent::onControllerChanged(bool present, const std::string& operatorName)
{
    supervisor_.setController(present);
    spdlog::info("agent: {}", present ? "console '" + operatorName + "' controls" : std::string("no controller"));
    evaluateAndSend(true);
}

void Agent::onDrive(const proto::Drive& drive)
{
    // The newest frame's arrival, not the last tick's view of it: the tick
    // may be a slow one (the output was zero).
    supervisor_.onFrame(capture_->stats().lastFrameSteadyUs.load());
    supervisor_.onDrive(drive.speed_mps(), drive.steering_rad(), drive.deadman_held());
    evaluateAndSend(false);
}

void Agent::onStop(bool estop)
{
    supervisor_.onStop(estop);
    spdlog::warn("agent: {} from a console", estop ? "e-stop" : "stop");
    evaluateAndSend(true);
}

void Agent::onResetEstop()
{
    supervisor_.resetEstop();
    spdlog::info("agent: e-stop reset");
    evaluateAndSend(true);
}

proto::Status Agent::buildStatus()
{
    proto::Status st;
    st.set_agent_time_us(static_cast<std::uint64_t>(systemNowUs()));
    proto::CameraStatus* cam = st.mutable_camera();
    const CaptureStats& cs = capture_->stats();
    const bool fresh = clock_.nowUs() - cs.lastFrameSteadyUs.load() <= config_.safety.cameraTimeoutMs * 1000LL;
    cam->set_state(cs.connected && fresh ? proto::LINK_STATE_UP
                   : cs.connected        ? proto::LINK_STATE_CONNECTING
                                         : proto::LINK_STATE_DOWN);
    cam->set_source(capture_->describe());
    cam->set_fps(capture_->measuredFps());
    cam->set_width(static_cast<std::uint32_t>(cs.width.load()));
    cam->set_height(static_cast<std::uint32_t>(cs.height.load()));
    cam->set_frames_received(cs.framesReceived.load());
    cam->set_frames_dropped(frames_.dropped());
    cam->set_reconnects(cs.reconnects.load());
    cam->set_last_error(capture_->lastError());
    st.set_merlin_link(toProto(link_->state()));
    proto::DriveState* drive = st.mutable_drive();
    drive->set_commanded_speed_mps(lastOutput_.commandedSpeedMps);
    drive->set_commanded_steering_rad(lastOutput_.commandedSteeringRad);
    drive->set_output_speed_mps(lastOutput_.speedMps);
    drive->set_output_steering_rad(lastOutput_.steeringRad);
    for (StopReason r : lastOutput_.reasons) {
        drive->add_stop_reasons(toProto(r));
    }
    drive->set_estop_latched(lastOutput_.estopLatched);
    const PipelineSnapshot snap = pipeline_->snapshot();
    st.set_detector(snap.detector);
    st.set_detector_ready(snap.ready);
    proto::DetectorCalibration* calibration = st.mutable_calibration();
    calibration->set_mode(std::string(vision::calibrationModeName(snap.calibration.mode)));
    calibration->set_degraded(vision::degradedCalibration(snap.calibration.mode));
    calibration->set_summary(snap.calibration.summary);
    calibration->set_pattern_dots(static_cast<std::uint32_t>(std::max(0, snap.calibration.patternDots)));
    calibration->set_valid_dots(static_cast<std::uint32_t>(std::max(0, snap.calibration.validDots)));
    calibration->set_reliable_dots(static_cast<std::uint32_t>(std::max(0, snap.calibration.reliableDots)));
    st.set_detect_fps(snap.detectFps);
    st.set_detect_latency_ms_median(snap.detectMedianMs);
    st.set_capture_to_send_ms_median(server_->takeSendLatencyMedianMs());
    const double cpu = processCpuSeconds();
    const std::int64_t wall = steadyNowUs();
    if (wall > lastCpuWallUs_) {
        st.set_cpu_percent(100.0 * (cpu - lastCpuS_) / (static_cast<double>(wall - lastCpuWallUs_) * 1e-6));
    }
    lastCpuS_ = cpu;
    lastCpuWallUs_ = wall;
    st.set_rss_bytes(residentBytes());
    st.set_recording(recorder_->state().recording);
    st.set_agent_stalls(supervisor_.stalls());
    return st;
}

void Agent::sendStatus()
{
    if (!server_ || !capture_ || !pipeline_) {
        return;
    }
    server_->broadcastStatus(buildStatus());
}

std::vector<vision::ParamDescriptor> Agent::agentDescriptors() const
{
    std::vector<vision::ParamDescriptor> list;
    vision::ParamDescriptor det;
    det.name = "agent.detector";
    det.group = "Agent";
    det.label = "Detector";
    det.type = vision::ParamType::Enum;
    det.choices = vision::detectorNames();
    det.defaultValue = std::string("lattice");
    det.help = "obstacle detector; switching recalibrates from the next frames";
    list.push_back(det);
    vision::ParamDescriptor recal;
    recal.name = "agent.recalibrate";
    recal.group = "Agent";
    recal.label = "Recalibrate";
    recal.type = vision::ParamType::Bool;
    recal.defaultValue = false;
    recal.help = "set true to learn the flat-ground reference again from the next frames";
    list.push_back(recal);
    if (capture_ && capture_->supportsSettings()) {
        vision::ParamDescriptor res;
        res.name = "camera.resolution";
        res.group = "Camera";
        res.label = "Resolution";
        res.type = vision::ParamType::Enum;
        res.choices = resolutions();
        res.defaultValue = std::string("320x240");
        list.push_back(res);
        list.push_back(intParam("camera.fps", "Frame rate", 1, 30, 5, "fps", "camera frames per second"));
        list.push_back(intParam("camera.compression", "Compression", 0, 100, 30, "",
                                "JPEG compression (Axis: 0 = best quality)"));
        list.push_back(intParam("camera.colour_level", "Colour level", 0, 100, 100, "",
                                "colour saturation (Axis colour level)"));
    }
    return list;
}

proto::ConfigState Agent::configState()
{
    proto::ConfigState state;
    for (const auto& d : agentDescriptors()) {
        *state.add_descriptors() = toProto(d);
    }
    const PipelineSnapshot snap = pipeline_->snapshot();
    for (const auto& d : snap.descriptors) {
        *state.add_descriptors() = toProto(d);
    }
    *state.add_values() = toProto("agent.detector", vision::ParamValue(snap.detector));
    *state.add_values() = toProto("agent.recalibrate", vision::ParamValue(false));
    if (capture_->supportsSettings()) {
        *state.add_values() = toProto("camera.resolution", vision::ParamValue(std::to_string(camera_.width) + "x" +
                                                                              std::to_string(camera_.height)));
        *state.add_values() = toProto("camera.fps", vision::ParamValue(static_cast<std::int64_t>(camera_.fps)));
        *state.add_values() = toProto("camera.compression", vision::ParamValue(static_cast<std::int64_t>(camera_.compression)));
        *state.add_values() = toProto("camera.colour_level", vision::ParamValue(static_cast<std::int64_t>(camera_.colourLevel)));
    }
    for (const auto& [name, value] : snap.values) {
        *state.add_values() = toProto(name, value);
    }
    state.set_revision(configRevision_);
    return state;
}

}  // namespace activelight::agent
