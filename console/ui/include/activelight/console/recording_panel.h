// Recording controls: clip name, start/stop of the agent's recorder, and the
// clip name, duration and frame count the agent reports.
#pragma once

#include <QElapsedTimer>
#include <QTimer>
#include <QWidget>

class QLabel;
class QLineEdit;
class QPushButton;

namespace activelight::proto {
class RecordState;
}

namespace activelight::console {

class AgentConnection;

class RecordingPanel final : public QWidget {
    Q_OBJECT
public:
    explicit RecordingPanel(AgentConnection* connection, QWidget* parent = nullptr);

    void applyRecordState(const proto::RecordState& state);
    void setControlling(bool controlling);
    bool isRecording() const { return recording_; }
    QString stateText() const;

private:
    void refreshButton();
    void refreshText();

    AgentConnection* connection_;
    QLineEdit* name_ = nullptr;
    QPushButton* button_ = nullptr;
    QLabel* state_ = nullptr;
    QTimer tick_;             // advances the shown duration between agent reports
    QElapsedTimer sinceReport_;
    double reportedDuration_ = 0.0;
    QString clipName_;
    quint64 frames_ = 0;
    QString error_;
    bool recording_ = false;
    bool controlling_ = false;
};

}  // namespace activelight::console
