// Stop reason, link state and calibration mode texts.
#include "activelight/console/stop_reasons.h"

#include "activelight.pb.h"

#include <QCoreApplication>

namespace activelight::console {

QString stopReasonText(int reason)
{
    auto tr = [](const char* s) { return QCoreApplication::translate("StopReason", s); };
    switch (reason) {
    case proto::STOP_REASON_NO_CONTROLLER: return tr("No console holds control");
    case proto::STOP_REASON_DEADMAN: return tr("Dead-man: drive commands stopped arriving");
    case proto::STOP_REASON_CAMERA_LOST: return tr("Camera lost: no frame within the camera timeout");
    case proto::STOP_REASON_LINK_DOWN: return tr("MERLIN serial link is down");
    case proto::STOP_REASON_OBSTACLE: return tr("Obstacle in the direction of travel");
    case proto::STOP_REASON_ESTOP: return tr("Emergency stop latched");
    case proto::STOP_REASON_OPERATOR_STOP: return tr("Stopped by the operator");
    case proto::STOP_REASON_AWAITING_COMMAND: return tr("Stopped: waiting for a fresh drive command");
    case proto::STOP_REASON_DETECTOR_NOT_READY: return tr("Detector still calibrating");
    case proto::STOP_REASON_SHUTDOWN: return tr("Agent shutting down");
    case proto::STOP_REASON_C167_WATCHDOG:
        return tr("Stopped by the C167's watchdog: waiting for a fresh drive command");
    case proto::STOP_REASON_AGENT_STALLED:
        return tr("Agent stalled (the C167's watchdog may have tripped): waiting for a fresh drive command");
    default: return tr("Stopped (reason %1)").arg(reason);
    }
}

QStringList stopReasonTexts(const proto::DriveState& drive)
{
    QStringList out;
    for (int r : drive.stop_reasons()) {
        out << stopReasonText(r);
    }
    return out;
}

QString linkStateText(int state)
{
    switch (state) {
    case proto::LINK_STATE_DOWN: return QStringLiteral("down");
    case proto::LINK_STATE_CONNECTING: return QStringLiteral("connecting");
    case proto::LINK_STATE_UP: return QStringLiteral("up");
    default: return QStringLiteral("unknown");
    }
}

QString calibrationModeText(const proto::DetectorCalibration& calibration)
{
    auto tr = [](const char* s) { return QCoreApplication::translate("CalibrationMode", s); };
    const std::string& mode = calibration.mode();
    if (mode == "none") {
        return tr("not calibrated");
    }
    if (mode == "reference") {
        return tr("reference pattern");
    }
    if (mode == "spot_lattice") {
        return tr("spot lattice, indexed from the spots");
    }
    if (mode == "rig_lattice") {
        return tr("spot lattice, placed by the rig");
    }
    if (mode == "block_coded") {
        return tr("HEAVILY BLOCK-CODED frames");
    }
    if (mode == "weak_pattern") {
        return tr("WEAK PATTERN");
    }
    return QString::fromStdString(mode);
}

bool calibrationDegraded(const proto::DetectorCalibration& calibration)
{
    return calibration.degraded() || calibration.mode() == "weak_pattern" || calibration.mode() == "block_coded";
}

}  // namespace activelight::console
