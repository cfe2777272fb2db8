// Words for the supervisor's stop reasons, the link states and the
// detector's calibration modes.
#pragma once

#include <QString>
#include <QStringList>

namespace activelight::proto {
class DetectorCalibration;
class DriveState;
}

namespace activelight::console {

// One sentence an operator understands, e.g. "Obstacle ahead in the direction of travel".
QString stopReasonText(int reason);
QStringList stopReasonTexts(const proto::DriveState& drive);
QString linkStateText(int state);

// The calibration mode in the operator's words, e.g. "WEAK PATTERN"; a mode
// this console does not know is given as sent.
QString calibrationModeText(const proto::DetectorCalibration& calibration);
// Less than the full obstacle detection: the agent says so, or the mode is
// one this console knows to be degraded (weak_pattern, block_coded).
bool calibrationDegraded(const proto::DetectorCalibration& calibration);

}  // namespace activelight::console
