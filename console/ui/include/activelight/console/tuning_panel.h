// Tuning panel built entirely from the agent's ParamDescriptors: a method
// selector, one group box per descriptor group with sliders + spin boxes,
// combo boxes and check boxes; changes go live (coalesced), rejections are
// shown next to the control; terrain profiles are saved and loaded as JSON.
#pragma once

#include <QHash>
#include <QSettings>
#include <QString>
#include <QTimer>
#include <QVariant>
#include <QWidget>

#include <map>
#include <memory>
#include <vector>

class QComboBox;
class QLabel;
class QPushButton;
class QVBoxLayout;

namespace activelight::proto {
class ConfigState;
class ConfigResult;
class ParamDescriptor;
class ParamValue;
}  // namespace activelight::proto

namespace activelight::console {

class AgentConnection;
struct ParamControl;
class HueRangeBar;

// True when OpenCV hue `hue` (0..179) lies in [low, high]; when low > high the
// range wraps through 0, as red does (e.g. 170..10).
bool hueInRange(int low, int high, int hue);

class TuningPanel final : public QWidget {
    Q_OBJECT
public:
    TuningPanel(AgentConnection* connection, QSettings* settings, QWidget* parent = nullptr);
    ~TuningPanel() override;

    void applyConfigState(const proto::ConfigState& state);
    void applyConfigResult(const proto::ConfigResult& result);
    void setControlling(bool controlling);
    void clear();  // connection lost: controls become stale

    // Where profiles are saved (default: the user's data directory).
    void setProfileDirectory(const QString& path);
    QString profileDirectory() const { return profileDir_; }
    bool saveProfile(const QString& name, QString* error = nullptr);
    bool loadProfile(const QString& name, QString* error = nullptr);
    QStringList profileNames() const;

    // Introspection (tests, status line).
    QWidget* controlFor(const QString& name) const;  // the slider/combo/check box
    QString errorFor(const QString& name) const;     // "" when the agent accepted it
    QVariant valueFor(const QString& name) const;
    int controlCount() const;
    std::uint64_t revision() const { return revision_; }

signals:
    void statusMessage(const QString& text);

private:
    void rebuild(const proto::ConfigState& state);
    QWidget* buildControl(ParamControl& control);
    QWidget* buildNumber(ParamControl& control);
    void setControlValue(ParamControl& control, const QVariant& value);
    void userChanged(const QString& name, const QVariant& value);
    void flushPending();
    void refreshProfiles();
    void rememberLastValues();
    void restoreLastValues();
    std::vector<proto::ParamValue> currentValues() const;
    void updateEnabled();
    void refreshHueBars();

    AgentConnection* connection_;
    QSettings* settings_;  // not owned
    QString profileDir_;
    QVBoxLayout* groupsLayout_ = nullptr;
    QWidget* groupsHost_ = nullptr;
    QLabel* header_ = nullptr;
    QComboBox* method_ = nullptr;  // mirrors the promoted method descriptor
    QComboBox* profiles_ = nullptr;
    QPushButton* saveButton_ = nullptr;
    QPushButton* loadButton_ = nullptr;
    QPushButton* restoreButton_ = nullptr;
    QString methodName_;  // descriptor name of the method selector, "" if none
    std::map<QString, std::unique_ptr<ParamControl>> controls_;
    std::vector<QString> order_;  // descriptor order
    // "<prefix>" -> bar drawn under the prefix.hue_low / prefix.hue_high pair.
    std::map<QString, HueRangeBar*> hueBars_;
    std::map<QString, QVariant> pending_;  // changed, not yet sent
    std::map<std::uint64_t, std::vector<QString>> inFlight_;  // request id -> names
    QTimer flushTimer_;
    bool controlling_ = false;
    std::uint64_t revision_ = 0;
};

}  // namespace activelight::console
