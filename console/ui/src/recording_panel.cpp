// RecordingPanel: start/stop the agent's recorder.
#include "activelight/console/recording_panel.h"

#include "activelight.pb.h"
#include "activelight/console/agent_connection.h"

#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QRegularExpressionValidator>
#include <QVBoxLayout>

namespace activelight::console {

RecordingPanel::RecordingPanel(AgentConnection* connection, QWidget* parent)
    : QWidget(parent), connection_(connection)
{
    auto* layout = new QVBoxLayout(this);
    auto* form = new QFormLayout;
    name_ = new QLineEdit(this);
    name_->setPlaceholderText(tr("empty = timestamped"));
    // A clip is a folder on the rover: keep names to safe file-name characters.
    name_->setValidator(new QRegularExpressionValidator(QRegularExpression(QStringLiteral("[A-Za-z0-9_.-]{0,64}")), name_));
    form->addRow(tr("Clip name"), name_);
    layout->addLayout(form);
    button_ = new QPushButton(this);
    button_->setMinimumHeight(36);
    layout->addWidget(button_);
    state_ = new QLabel(tr("Not recording"), this);
    state_->setWordWrap(true);
    layout->addWidget(state_);
    layout->addStretch(1);
    connect(button_, &QPushButton::clicked, this, [this] {
        if (recording_) {
            connection_->stopRecording();
        } else {
            connection_->startRecording(name_->text());
        }
    });
    tick_.setInterval(500);
    connect(&tick_, &QTimer::timeout, this, &RecordingPanel::refreshText);
    refreshButton();
}

void RecordingPanel::setControlling(bool controlling)
{
    controlling_ = controlling;
    refreshButton();
}

void RecordingPanel::refreshButton()
{
    button_->setText(recording_ ? tr("■  Stop recording") : tr("●  Start recording"));
    button_->setStyleSheet(recording_ ? QStringLiteral("background:#a02020; color:white; font-weight:bold")
                                      : QString());
    button_->setEnabled(controlling_);
    button_->setToolTip(controlling_ ? QString() : tr("Take control to record"));
}

void RecordingPanel::applyRecordState(const proto::RecordState& state)
{
    recording_ = state.recording();
    clipName_ = QString::fromStdString(state.clip_name());
    reportedDuration_ = state.duration_s();
    frames_ = state.frames();
    error_ = QString::fromStdString(state.error());
    sinceReport_.start();
    if (recording_) {
        tick_.start();
    } else {
        tick_.stop();
    }
    refreshText();
    refreshButton();
}

void RecordingPanel::refreshText()
{
    QString text;
    if (recording_) {
        // The agent reports on start/stop; between reports the duration runs on here.
        const double duration = reportedDuration_ + double(sinceReport_.elapsed()) / 1000.0;
        text = tr("<b style='color:#ff5050'>● REC</b> %1 — %2 s").arg(clipName_.toHtmlEscaped()).arg(duration, 0, 'f', 1);
    } else if (!clipName_.isEmpty()) {
        text = tr("Last clip %1 — %2 s, %3 frames").arg(clipName_.toHtmlEscaped()).arg(reportedDuration_, 0, 'f', 1).arg(frames_);
    } else {
        text = tr("Not recording");
    }
    if (!error_.isEmpty()) {
        text += tr("<br><b style='color:#ff5050'>Error:</b> %1").arg(error_.toHtmlEscaped());
    }
    state_->setText(text);
}

QString RecordingPanel::stateText() const { return state_->text(); }

}  // namespace activelight::console
