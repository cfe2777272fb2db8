// Words for the supervisor's stop reasons and the link states.
#pragma once

#include <QString>
#include <QStringList>

namespace activelight::proto {
class DriveState;
}

namespace activelight::console {

// One sentence an operator understands, e.g. "Obstacle ahead in the direction of travel".
QString stopReasonText(int reason);
QStringList stopReasonTexts(const proto::DriveState& drive);
QString linkStateText(int state);

}  // namespace activelight::console
