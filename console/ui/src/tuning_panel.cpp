// TuningPanel: descriptor-driven tuning controls, live ConfigSet, profiles.
#include "activelight/console/tuning_panel.h"

#include "activelight.pb.h"
#include "activelight/console/agent_connection.h"
#include "activelight/console/param_profile.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFile>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPushButton>
#include <QSaveFile>
#include <QScrollArea>
#include <QSlider>
#include <QSpinBox>
#include <QStandardPaths>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>

namespace activelight::console {

struct ParamControl {
    proto::ParamDescriptor descriptor;
    QWidget* input = nullptr;  // the widget a user operates (slider, combo, check, edit)
    QSlider* slider = nullptr;
    QDoubleSpinBox* doubleSpin = nullptr;
    QSpinBox* intSpin = nullptr;
    QComboBox* combo = nullptr;
    QCheckBox* check = nullptr;
    QLineEdit* edit = nullptr;
    QLabel* error = nullptr;
    double sliderStep = 1.0;  // value per slider tick (numbers)
    QVariant value;
};

bool hueInRange(int low, int high, int hue)
{
    return low <= high ? (hue >= low && hue <= high) : (hue >= low || hue <= high);
}

// The OpenCV hue circle (0..179) with the selected range bright and the rest
// dimmed, so a wrap-around range for red reads at a glance.
class HueRangeBar final : public QWidget {
public:
    explicit HueRangeBar(QWidget* parent) : QWidget(parent)
    {
        setMinimumHeight(14);
        setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
    }
    void setRange(int low, int high)
    {
        low_ = low;
        high_ = high;
        update();
    }
    QSize sizeHint() const override { return {180, 14}; }

protected:
    void paintEvent(QPaintEvent*) override
    {
        QPainter p(this);
        const int w = std::max(1, width());
        for (int x = 0; x < w; ++x) {
            const int hue = x * 180 / w;
            const bool in = hueInRange(low_, high_, hue);
            p.setPen(QColor::fromHsv(hue * 2, in ? 255 : 90, in ? 255 : 70));
            p.drawLine(x, 0, x, height());
        }
    }

private:
    int low_ = 0;
    int high_ = 179;
};

namespace {

constexpr int kMaxSliderTicks = 2000;
constexpr int kCoalesceMs = 120;  // at most ~8 ConfigSets a second while dragging

bool isMethodDescriptor(const proto::ParamDescriptor& d)
{
    if (d.type() != proto::PARAM_TYPE_ENUM) {
        return false;
    }
    const bool lattice = std::find(d.choices().begin(), d.choices().end(), "lattice") != d.choices().end();
    const QString name = QString::fromStdString(d.name());
    return lattice && (name.contains(QLatin1String("detector")) || name.contains(QLatin1String("method")));
}

QString keyOf(const std::string& s) { return QString::fromStdString(s); }

}  // namespace

TuningPanel::TuningPanel(AgentConnection* connection, QSettings* settings, QWidget* parent)
    : QWidget(parent), connection_(connection), settings_(settings)
{
    profileDir_ = QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) + QStringLiteral("/profiles");
    auto* layout = new QVBoxLayout(this);
    header_ = new QLabel(tr("Waiting for the agent's parameters…"), this);
    header_->setWordWrap(true);
    layout->addWidget(header_);

    auto* methodRow = new QHBoxLayout;
    auto* methodLabel = new QLabel(tr("<b>Method</b>"), this);
    method_ = new QComboBox(this);
    method_->setObjectName(QStringLiteral("methodSelector"));
    method_->setEnabled(false);
    methodRow->addWidget(methodLabel);
    methodRow->addWidget(method_, 1);
    layout->addLayout(methodRow);
    connect(method_, &QComboBox::activated, this, [this](int index) {
        if (!methodName_.isEmpty()) {
            userChanged(methodName_, method_->itemText(index));
        }
    });

    auto* profileRow = new QHBoxLayout;
    profiles_ = new QComboBox(this);
    profiles_->setEditable(false);
    profiles_->setToolTip(tr("Saved terrain profiles"));
    saveButton_ = new QPushButton(tr("Save as…"), this);
    loadButton_ = new QPushButton(tr("Load"), this);
    restoreButton_ = new QPushButton(tr("Restore last"), this);
    restoreButton_->setToolTip(tr("Send the values last used with this console"));
    profileRow->addWidget(new QLabel(tr("Profile"), this));
    profileRow->addWidget(profiles_, 1);
    profileRow->addWidget(loadButton_);
    profileRow->addWidget(saveButton_);
    profileRow->addWidget(restoreButton_);
    layout->addLayout(profileRow);
    connect(saveButton_, &QPushButton::clicked, this, [this] {
        bool ok = false;
        const QString name = QInputDialog::getText(this, tr("Save terrain profile"), tr("Profile name:"),
                                                   QLineEdit::Normal, profiles_->currentText(), &ok);
        QString error;
        if (ok && !name.trimmed().isEmpty() && !saveProfile(name.trimmed(), &error)) {
            emit statusMessage(error);
        }
    });
    connect(loadButton_, &QPushButton::clicked, this, [this] {
        QString error;
        if (!profiles_->currentText().isEmpty() && !loadProfile(profiles_->currentText(), &error)) {
            emit statusMessage(error);
        }
    });
    connect(restoreButton_, &QPushButton::clicked, this, &TuningPanel::restoreLastValues);

    auto* scroll = new QScrollArea(this);
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    // Controls shrink to the panel's width instead of hiding behind a scroll bar.
    scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    groupsHost_ = new QWidget(scroll);
    groupsLayout_ = new QVBoxLayout(groupsHost_);
    groupsLayout_->addStretch(1);
    scroll->setWidget(groupsHost_);
    layout->addWidget(scroll, 1);

    flushTimer_.setSingleShot(true);
    connect(&flushTimer_, &QTimer::timeout, this, &TuningPanel::flushPending);
    refreshProfiles();
    updateEnabled();
}

TuningPanel::~TuningPanel() = default;

void TuningPanel::setProfileDirectory(const QString& path)
{
    profileDir_ = path;
    refreshProfiles();
}

void TuningPanel::clear()
{
    pending_.clear();
    inFlight_.clear();
    flushTimer_.stop();
    controlling_ = false;
    header_->setText(tr("Connection lost: values shown are the last known ones"));
    updateEnabled();
}

void TuningPanel::setControlling(bool controlling)
{
    controlling_ = controlling;
    updateEnabled();
}

void TuningPanel::updateEnabled()
{
    const bool on = controlling_ && !controls_.empty();
    groupsHost_->setEnabled(on);
    method_->setEnabled(on && !methodName_.isEmpty());
    loadButton_->setEnabled(on && profiles_->count() > 0);
    restoreButton_->setEnabled(on);
    saveButton_->setEnabled(!controls_.empty());
    if (!controls_.empty()) {
        header_->setText(controlling_ ? tr("Changes apply live (config revision %1)").arg(revision_)
                                      : tr("Watching only: take control to tune (revision %1)").arg(revision_));
    }
}

void TuningPanel::applyConfigState(const proto::ConfigState& state)
{
    revision_ = state.revision();
    bool same = static_cast<std::size_t>(state.descriptors_size()) == order_.size();
    for (int i = 0; same && i < state.descriptors_size(); ++i) {
        same = keyOf(state.descriptors(i).name()) == order_[static_cast<std::size_t>(i)];
    }
    if (!same) {
        rebuild(state);
    }
    for (const auto& v : state.values()) {
        const QString name = keyOf(v.name());
        auto it = controls_.find(name);
        // A value the operator is still dragging, not yet sent, or sent and not
        // yet answered wins over an older state.
        const bool inFlight = std::any_of(inFlight_.begin(), inFlight_.end(), [&](const auto& entry) {
            return std::find(entry.second.begin(), entry.second.end(), name) != entry.second.end();
        });
        if (it == controls_.end() || pending_.count(name) != 0 || inFlight ||
            (it->second->slider != nullptr && it->second->slider->isSliderDown())) {
            continue;
        }
        setControlValue(*it->second, paramToVariant(v));
    }
    refreshHueBars();
    updateEnabled();
}

void TuningPanel::rebuild(const proto::ConfigState& state)
{
    controls_.clear();
    order_.clear();
    hueBars_.clear();
    methodName_.clear();
    method_->clear();
    while (groupsLayout_->count() > 1) {
        QLayoutItem* item = groupsLayout_->takeAt(0);
        delete item->widget();
        delete item;
    }
    std::map<QString, std::pair<QGroupBox*, QGridLayout*>> groups;
    for (const auto& d : state.descriptors()) {
        auto control = std::make_unique<ParamControl>();
        control->descriptor = d;
        const QString name = keyOf(d.name());
        order_.push_back(name);
        if (methodName_.isEmpty() && isMethodDescriptor(d)) {
            methodName_ = name;
            for (const auto& c : d.choices()) {
                method_->addItem(keyOf(c));
            }
            control->combo = method_;
            control->input = method_;
            controls_[name] = std::move(control);
            continue;
        }
        const QString groupName = d.group().empty() ? tr("Other") : keyOf(d.group());
        auto& group = groups[groupName];
        if (group.first == nullptr) {
            group.first = new QGroupBox(groupName, groupsHost_);
            group.second = new QGridLayout(group.first);
            group.second->setColumnStretch(1, 1);
            groupsLayout_->insertWidget(groupsLayout_->count() - 1, group.first);
        }
        QGridLayout* grid = group.second;
        const int row = grid->rowCount();
        auto* label = new QLabel(d.label().empty() ? name : keyOf(d.label()), group.first);
        label->setToolTip(QStringLiteral("%1\n%2").arg(name, keyOf(d.help())));
        label->setWordWrap(true);
        label->setMinimumWidth(90);
        grid->addWidget(label, row, 0);
        grid->addWidget(buildControl(*control), row, 1);
        grid->addWidget(new QLabel(keyOf(d.unit()), group.first), row, 2);
        control->error = new QLabel(group.first);
        control->error->setStyleSheet(QStringLiteral("color: #ff5050; font-weight: bold;"));
        control->error->setWordWrap(true);
        control->error->hide();
        grid->addWidget(control->error, row + 1, 0, 1, 3);
        controls_[name] = std::move(control);
        if (name.endsWith(QLatin1String(".hue_high")) &&
            controls_.count(name.chopped(4) + QStringLiteral("low")) != 0) {
            auto* bar = new HueRangeBar(group.first);
            bar->setToolTip(tr("Selected hue range (wraps through 0 for red)"));
            grid->addWidget(bar, row + 2, 1, 1, 2);
            hueBars_[name.chopped(9)] = bar;
        }
    }
}

void TuningPanel::refreshHueBars()
{
    for (auto& [prefix, bar] : hueBars_) {
        const QVariant lo = valueFor(prefix + QStringLiteral(".hue_low"));
        const QVariant hi = valueFor(prefix + QStringLiteral(".hue_high"));
        if (lo.isValid() && hi.isValid()) {
            bar->setRange(lo.toInt(), hi.toInt());
        }
    }
}

QWidget* TuningPanel::buildControl(ParamControl& control)
{
    const auto& d = control.descriptor;
    const QString name = keyOf(d.name());
    switch (d.type()) {
    case proto::PARAM_TYPE_BOOL:
        control.check = new QCheckBox(groupsHost_);
        control.input = control.check;
        connect(control.check, &QCheckBox::toggled, this, [this, name](bool on) { userChanged(name, on); });
        return control.check;
    case proto::PARAM_TYPE_ENUM:
        control.combo = new QComboBox(groupsHost_);
        for (const auto& c : d.choices()) {
            control.combo->addItem(keyOf(c));
        }
        control.input = control.combo;
        connect(control.combo, &QComboBox::activated, this,
                [this, name, combo = control.combo](int i) { userChanged(name, combo->itemText(i)); });
        return control.combo;
    case proto::PARAM_TYPE_STRING:
        control.edit = new QLineEdit(groupsHost_);
        control.input = control.edit;
        connect(control.edit, &QLineEdit::editingFinished, this,
                [this, name, edit = control.edit] { userChanged(name, edit->text()); });
        return control.edit;
    default:
        return buildNumber(control);
    }
}

QWidget* TuningPanel::buildNumber(ParamControl& control)
{
    const auto& d = control.descriptor;
    const QString name = keyOf(d.name());
    const bool isInt = d.type() == proto::PARAM_TYPE_INT;
    const double lo = std::min(d.min(), d.max());
    const double hi = std::max(d.min(), d.max());
    double step = d.step() > 0 ? d.step() : (isInt ? 1.0 : (hi - lo) / 1000.0);
    if (step <= 0) {
        step = 1.0;
    }
    const double ticks = std::min<double>(kMaxSliderTicks, std::ceil((hi - lo) / step));
    control.sliderStep = ticks > 0 ? (hi - lo) / ticks : 1.0;
    auto* box = new QWidget(groupsHost_);
    auto* row = new QHBoxLayout(box);
    row->setContentsMargins(0, 0, 0, 0);
    control.slider = new QSlider(Qt::Horizontal, box);
    control.slider->setRange(0, static_cast<int>(ticks));
    control.slider->setMinimumWidth(70);
    row->addWidget(control.slider, 1);
    control.input = control.slider;
    auto fromTick = [lo, s = control.sliderStep](int t) { return lo + t * s; };
    auto toTick = [lo, s = control.sliderStep](double v) { return static_cast<int>(std::lround((v - lo) / s)); };
    if (isInt) {
        control.intSpin = new QSpinBox(box);
        control.intSpin->setRange(static_cast<int>(lo), static_cast<int>(hi));
        control.intSpin->setSingleStep(static_cast<int>(std::max(1.0, step)));
        row->addWidget(control.intSpin);
        QSpinBox* spin = control.intSpin;
        connect(control.slider, &QSlider::valueChanged, this, [=, this](int t) {
            const auto v = static_cast<qlonglong>(std::llround(fromTick(t)));
            QSignalBlocker block(spin);
            spin->setValue(static_cast<int>(v));
            userChanged(name, v);
        });
        connect(spin, &QSpinBox::valueChanged, this, [=, this, slider = control.slider](int v) {
            QSignalBlocker block(slider);
            slider->setValue(toTick(v));
            userChanged(name, static_cast<qlonglong>(v));
        });
    } else {
        control.doubleSpin = new QDoubleSpinBox(box);
        const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step))), 0, 6);
        control.doubleSpin->setDecimals(decimals);
        control.doubleSpin->setRange(lo, hi);
        control.doubleSpin->setSingleStep(step);
        row->addWidget(control.doubleSpin);
        QDoubleSpinBox* spin = control.doubleSpin;
        connect(control.slider, &QSlider::valueChanged, this, [=, this](int t) {
            QSignalBlocker block(spin);
            spin->setValue(fromTick(t));
            userChanged(name, fromTick(t));
        });
        connect(spin, &QDoubleSpinBox::valueChanged, this, [=, this, slider = control.slider](double v) {
            QSignalBlocker block(slider);
            slider->setValue(toTick(v));
            userChanged(name, v);
        });
    }
    return box;
}

void TuningPanel::setControlValue(ParamControl& control, const QVariant& value)
{
    control.value = value;
    const double lo = std::min(control.descriptor.min(), control.descriptor.max());
    if (control.slider != nullptr) {
        QSignalBlocker block(control.slider);
        control.slider->setValue(static_cast<int>(std::lround((value.toDouble() - lo) / control.sliderStep)));
    }
    if (control.doubleSpin != nullptr) {
        QSignalBlocker block(control.doubleSpin);
        control.doubleSpin->setValue(value.toDouble());
    }
    if (control.intSpin != nullptr) {
        QSignalBlocker block(control.intSpin);
        control.intSpin->setValue(value.toInt());
    }
    if (control.combo != nullptr) {
        QSignalBlocker block(control.combo);
        control.combo->setCurrentIndex(control.combo->findText(value.toString()));
    }
    if (control.check != nullptr) {
        QSignalBlocker block(control.check);
        control.check->setChecked(value.toBool());
    }
    if (control.edit != nullptr) {
        QSignalBlocker block(control.edit);
        control.edit->setText(value.toString());
    }
}

void TuningPanel::userChanged(const QString& name, const QVariant& value)
{
    auto it = controls_.find(name);
    if (it == controls_.end() || !controlling_) {
        return;
    }
    it->second->value = value;
    pending_[name] = value;
    refreshHueBars();
    if (!flushTimer_.isActive()) {
        flushTimer_.start(kCoalesceMs);
    }
}

void TuningPanel::flushPending()
{
    if (pending_.empty()) {
        return;
    }
    std::vector<proto::ParamValue> values;
    std::vector<QString> names;
    for (const auto& [name, value] : pending_) {
        values.push_back(variantToParam(name, value, controls_.at(name)->descriptor.type()));
        names.push_back(name);
    }
    const std::uint64_t id = connection_->sendConfig(values);
    if (id == 0) {
        emit statusMessage(tr("Not connected: the change was not sent"));
        return;
    }
    pending_.clear();
    inFlight_[id] = std::move(names);
}

void TuningPanel::applyConfigResult(const proto::ConfigResult& result)
{
    auto it = inFlight_.find(result.request_id());
    std::vector<QString> names;
    if (it != inFlight_.end()) {
        names = std::move(it->second);
        inFlight_.erase(it);
    }
    for (const QString& name : names) {
        if (auto c = controls_.find(name); c != controls_.end() && c->second->error) {
            c->second->error->hide();
            c->second->error->clear();
        }
    }
    if (result.ok()) {
        revision_ = std::max<std::uint64_t>(revision_, result.revision());
        rememberLastValues();
        updateEnabled();
        return;
    }
    for (const auto& e : result.errors()) {
        const QString name = keyOf(e.name());
        const QString text = tr("Rejected: %1").arg(keyOf(e.message()));
        auto c = controls_.find(name);
        if (c != controls_.end() && c->second->error != nullptr) {
            c->second->error->setText(text);
            c->second->error->show();
        } else if (c != controls_.end()) {
            header_->setText(QStringLiteral("%1: %2").arg(name, text));
        }
    }
    emit statusMessage(tr("The agent rejected %n value(s); nothing was applied", nullptr, result.errors_size()));
    // The set was atomic and refused as a whole: show the agent's real values again.
    connection_->requestConfig();
}

std::vector<proto::ParamValue> TuningPanel::currentValues() const
{
    std::vector<proto::ParamValue> values;
    for (const QString& name : order_) {
        const auto& c = controls_.at(name);
        if (c->value.isValid()) {
            values.push_back(variantToParam(name, c->value, c->descriptor.type()));
        }
    }
    return values;
}

void TuningPanel::rememberLastValues()
{
    if (settings_ == nullptr) {
        return;
    }
    settings_->setValue(QStringLiteral("tuning/last"), profileToJson(QStringLiteral("last"), currentValues()));
}

void TuningPanel::restoreLastValues()
{
    if (settings_ == nullptr) {
        return;
    }
    const QByteArray json = settings_->value(QStringLiteral("tuning/last")).toByteArray();
    if (json.isEmpty()) {
        emit statusMessage(tr("No settings remembered yet"));
        return;
    }
    std::vector<proto::ParamDescriptor> descriptors;
    for (const QString& name : order_) {
        descriptors.push_back(controls_.at(name)->descriptor);
    }
    Expected<ParamProfile> profile = profileFromJson(json, descriptors);
    if (!profile) {
        emit statusMessage(tr("Remembered settings unusable: %1").arg(QString::fromStdString(profile.error())));
        return;
    }
    for (const auto& v : profile->values) {
        userChanged(keyOf(v.name()), paramToVariant(v));
        setControlValue(*controls_.at(keyOf(v.name())), paramToVariant(v));
    }
    flushPending();
}

QStringList TuningPanel::profileNames() const
{
    QStringList names;
    for (const QString& f : QDir(profileDir_).entryList({QStringLiteral("*.json")}, QDir::Files, QDir::Name)) {
        names << f.chopped(5);
    }
    return names;
}

void TuningPanel::refreshProfiles()
{
    const QString current = profiles_->currentText();
    profiles_->clear();
    profiles_->addItems(profileNames());
    profiles_->setCurrentIndex(std::max(0, profiles_->findText(current)));
}

bool TuningPanel::saveProfile(const QString& name, QString* error)
{
    if (controls_.empty()) {
        if (error) *error = tr("No parameters known yet: connect to an agent first");
        return false;
    }
    QDir().mkpath(profileDir_);
    const QString path = QDir(profileDir_).filePath(profileFileName(name));
    QSaveFile file(path);
    if (!file.open(QIODevice::WriteOnly) || file.write(profileToJson(name, currentValues())) < 0 || !file.commit()) {
        if (error) *error = tr("Cannot write %1: %2").arg(path, file.errorString());
        return false;
    }
    refreshProfiles();
    profiles_->setCurrentIndex(profiles_->findText(profileFileName(name).chopped(5)));
    emit statusMessage(tr("Profile saved to %1").arg(path));
    return true;
}

bool TuningPanel::loadProfile(const QString& name, QString* error)
{
    const QString path = QDir(profileDir_).filePath(profileFileName(name));
    QFile file(path);
    constexpr qint64 kMaxProfileBytes = 1024 * 1024;
    if (!file.open(QIODevice::ReadOnly) || file.size() > kMaxProfileBytes) {
        if (error) *error = tr("Cannot read %1: %2").arg(path, file.size() > kMaxProfileBytes ? tr("larger than 1 MiB") : file.errorString());
        return false;
    }
    std::vector<proto::ParamDescriptor> descriptors;
    for (const QString& n : order_) {
        descriptors.push_back(controls_.at(n)->descriptor);
    }
    Expected<ParamProfile> profile = profileFromJson(file.read(kMaxProfileBytes), descriptors);
    if (!profile) {
        if (error) *error = tr("%1: %2").arg(path, QString::fromStdString(profile.error()));
        return false;
    }
    if (!controlling_) {
        if (error) *error = tr("Take control before loading a profile");
        return false;
    }
    for (const auto& v : profile->values) {
        const QString key = keyOf(v.name());
        setControlValue(*controls_.at(key), paramToVariant(v));
        userChanged(key, paramToVariant(v));
    }
    flushPending();
    emit statusMessage(profile->skipped.isEmpty()
                           ? tr("Profile %1 sent").arg(name)
                           : tr("Profile %1 sent; not known to this agent: %2").arg(name, profile->skipped.join(", ")));
    return true;
}

QWidget* TuningPanel::controlFor(const QString& name) const
{
    auto it = controls_.find(name);
    return it == controls_.end() ? nullptr : it->second->input;
}

QString TuningPanel::errorFor(const QString& name) const
{
    auto it = controls_.find(name);
    return (it == controls_.end() || it->second->error == nullptr || it->second->error->isHidden())
               ? QString()
               : it->second->error->text();
}

QVariant TuningPanel::valueFor(const QString& name) const
{
    auto it = controls_.find(name);
    return it == controls_.end() ? QVariant() : it->second->value;
}

int TuningPanel::controlCount() const { return static_cast<int>(controls_.size()); }

}  // namespace activelight::console
