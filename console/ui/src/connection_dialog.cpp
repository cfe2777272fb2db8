// ConnectionDialog, recent agents and operator key files.
#include "activelight/console/connection_dialog.h"

#include "activelight/console/known_agents.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QFile>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPushButton>
#include <QSpinBox>
#include <QVBoxLayout>

#include <cctype>

namespace activelight::console {
namespace {

constexpr qint64 kMaxKeyBytes = 4096;
constexpr int kMaxRecent = 10;

}  // namespace

QString RecentAgent::label() const
{
    return operatorName.isEmpty() ? QStringLiteral("%1:%2").arg(host).arg(port)
                                  : QStringLiteral("%1@%2:%3").arg(operatorName, host).arg(port);
}

QList<RecentAgent> loadRecentAgents(QSettings& settings)
{
    QList<RecentAgent> out;
    const int n = settings.beginReadArray(QStringLiteral("recentAgents"));
    for (int i = 0; i < n && i < kMaxRecent; ++i) {
        settings.setArrayIndex(i);
        RecentAgent a;
        a.host = settings.value(QStringLiteral("host")).toString();
        a.port = static_cast<quint16>(settings.value(QStringLiteral("port")).toUInt());
        a.operatorName = settings.value(QStringLiteral("operator")).toString();
        a.keyFile = settings.value(QStringLiteral("keyFile")).toString();
        a.insecurePlaintext = settings.value(QStringLiteral("insecurePlaintext"), false).toBool();
        if (!a.host.isEmpty() && a.port != 0) {
            out << a;
        }
    }
    settings.endArray();
    return out;
}

void rememberAgent(QSettings& settings, const RecentAgent& agent)
{
    QList<RecentAgent> list = loadRecentAgents(settings);
    list.erase(std::remove_if(list.begin(), list.end(),
                              [&](const RecentAgent& a) {
                                  return a.host == agent.host && a.port == agent.port && a.operatorName == agent.operatorName;
                              }),
               list.end());
    list.prepend(agent);
    while (list.size() > kMaxRecent) {
        list.removeLast();
    }
    settings.beginWriteArray(QStringLiteral("recentAgents"), static_cast<int>(list.size()));
    for (int i = 0; i < list.size(); ++i) {
        settings.setArrayIndex(i);
        settings.setValue(QStringLiteral("host"), list[i].host);
        settings.setValue(QStringLiteral("port"), list[i].port);
        settings.setValue(QStringLiteral("operator"), list[i].operatorName);
        settings.setValue(QStringLiteral("keyFile"), list[i].keyFile);
        settings.setValue(QStringLiteral("insecurePlaintext"), list[i].insecurePlaintext);
    }
    settings.endArray();
}

Expected<QByteArray> loadOperatorKey(const QString& path)
{
    QFile file(path);
    if (!file.open(QIODevice::ReadOnly)) {
        return Status::error(QStringLiteral("key file %1: %2").arg(path, file.errorString()).toStdString());
    }
    if (file.size() > kMaxKeyBytes) {
        return Status::error(QStringLiteral("key file %1: larger than %2 bytes").arg(path).arg(kMaxKeyBytes).toStdString());
    }
    Expected<QByteArray> key = parseOperatorKey(file.read(kMaxKeyBytes));
    if (!key) {
        return Status::error(QStringLiteral("key file %1: %2").arg(path, QString::fromStdString(key.error())).toStdString());
    }
    return key;
}

Expected<QByteArray> parseOperatorKey(const QByteArray& hexText)
{
    QByteArray digits;
    for (const char c : hexText) {
        if (QChar::isSpace(static_cast<uchar>(c))) {
            continue;
        }
        if (!std::isxdigit(static_cast<unsigned char>(c))) {
            return Status::error("the key must be hexadecimal digits (as in the agent's server.operators[].key)");
        }
        digits.append(c);
    }
    if (digits.size() % 2 != 0 || digits.size() < 32) {
        return Status::error("the key must be an even number of hex digits, at least 32 (16 bytes)");
    }
    return QByteArray::fromHex(digits);
}

ConnectionDialog::ConnectionDialog(QSettings* settings, const RecentAgent& initial, QWidget* parent)
    : QDialog(parent), settings_(settings)
{
    setWindowTitle(tr("Connect to an ActiveLight agent"));
    auto* layout = new QVBoxLayout(this);
    auto* form = new QFormLayout;
    recentBox_ = new QComboBox(this);
    if (settings_ != nullptr) {
        recent_ = loadRecentAgents(*settings_);
    }
    recentBox_->addItem(tr("(new)"));
    for (const auto& a : recent_) {
        recentBox_->addItem(a.label());
    }
    form->addRow(tr("Recent"), recentBox_);
    host_ = new QLineEdit(this);
    port_ = new QSpinBox(this);
    port_->setRange(1, 65535);
    operator_ = new QLineEdit(this);
    keyFile_ = new QLineEdit(this);
    keyFile_->setPlaceholderText(tr("file holding the operator key"));
    auto* browse = new QPushButton(tr("Browse…"), this);
    auto* keyRow = new QHBoxLayout;
    keyRow->addWidget(keyFile_, 1);
    keyRow->addWidget(browse);
    key_ = new QLineEdit(this);
    key_->setEchoMode(QLineEdit::Password);
    key_->setPlaceholderText(tr("or type the key in hex (not remembered)"));
    form->addRow(tr("Host"), host_);
    form->addRow(tr("Port"), port_);
    form->addRow(tr("Operator"), operator_);
    form->addRow(tr("Key file"), keyRow);
    form->addRow(tr("Key"), key_);
    plaintext_ = new QCheckBox(tr("Plaintext, no TLS (agent started with --insecure-plaintext on this machine)"), this);
    form->addRow(QString(), plaintext_);
    pin_ = new QLabel(this);
    pin_->setWordWrap(true);
    pin_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    forget_ = new QPushButton(tr("Forget"), this);
    forget_->setToolTip(tr("Remove the pinned certificate, after the agent's certificate was replaced on purpose"));
    auto* pinRow = new QHBoxLayout;
    pinRow->addWidget(pin_, 1);
    pinRow->addWidget(forget_);
    form->addRow(tr("Certificate"), pinRow);
    expectedFingerprint_ = new QLineEdit(this);
    expectedFingerprint_->setObjectName(QStringLiteral("expectedFingerprint"));
    expectedFingerprint_->setPlaceholderText(tr("optional: SHA-256 from activelight-agent --print-fingerprint"));
    expectedFingerprint_->setToolTip(tr("Connect only to an agent with this certificate fingerprint, and pin it "
                                        "(replaces an old pin). Empty: the pin, or asking on first use."));
    form->addRow(tr("Expected fingerprint"), expectedFingerprint_);
    layout->addLayout(form);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    buttons->button(QDialogButtonBox::Ok)->setText(tr("Connect"));
    layout->addWidget(buttons);
    connect(buttons, &QDialogButtonBox::accepted, this, &ConnectionDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, this, &ConnectionDialog::reject);
    connect(browse, &QPushButton::clicked, this, [this] {
        const QString f = QFileDialog::getOpenFileName(this, tr("Operator key file"));
        if (!f.isEmpty()) {
            keyFile_->setText(f);
        }
    });
    connect(host_, &QLineEdit::textChanged, this, &ConnectionDialog::refreshPin);
    connect(port_, &QSpinBox::valueChanged, this, &ConnectionDialog::refreshPin);
    connect(forget_, &QPushButton::clicked, this, [this] {
        if (settings_ != nullptr) {
            KnownAgents(settings_).forget(host_->text().trimmed(), static_cast<quint16>(port_->value()));
        }
        refreshPin();
    });
    connect(recentBox_, &QComboBox::activated, this, [this](int i) {
        if (i > 0 && i - 1 < recent_.size()) {
            fill(recent_[i - 1]);
        }
    });
    fill(initial);
}

void ConnectionDialog::fill(const RecentAgent& a)
{
    host_->setText(a.host);
    port_->setValue(a.port);
    operator_->setText(a.operatorName);
    keyFile_->setText(a.keyFile);
    plaintext_->setChecked(a.insecurePlaintext);
    refreshPin();
}

void ConnectionDialog::refreshPin()
{
    const QString fp = settings_ != nullptr
                           ? KnownAgents(settings_).fingerprint(host_->text().trimmed(), static_cast<quint16>(port_->value()))
                           : QString();
    pin_->setText(fp.isEmpty() ? tr("not pinned yet: at the first connection you are shown its fingerprint "
                                    "and asked to confirm it (compare with activelight-agent "
                                    "--print-fingerprint), or enter it below")
                               : tr("pinned SHA-256 %1").arg(fp));
    forget_->setEnabled(!fp.isEmpty());
}

RecentAgent ConnectionDialog::recentAgent() const
{
    return {host_->text().trimmed(), static_cast<quint16>(port_->value()), operator_->text().trimmed(),
            keyFile_->text().trimmed(), plaintext_->isChecked()};
}

void ConnectionDialog::accept()
{
    const RecentAgent a = recentAgent();
    if (a.host.isEmpty()) {
        QMessageBox::warning(this, windowTitle(), tr("Enter the agent's host name or address."));
        return;
    }
    result_ = {a.host, a.port, a.operatorName, {}, a.insecurePlaintext, {}};
    if (!expectedFingerprint_->text().trimmed().isEmpty()) {
        Expected<QString> fp = parseFingerprint(expectedFingerprint_->text());
        if (!fp) {
            QMessageBox::warning(this, windowTitle(), tr("Expected fingerprint: %1").arg(QString::fromStdString(fp.error())));
            return;
        }
        result_.expectedFingerprint = *fp;
    }
    if (!key_->text().isEmpty()) {
        Expected<QByteArray> key = parseOperatorKey(key_->text().toUtf8());
        if (!key) {
            QMessageBox::warning(this, windowTitle(), QString::fromStdString(key.error()));
            return;
        }
        result_.key = *key;
    } else if (!a.keyFile.isEmpty()) {
        Expected<QByteArray> key = loadOperatorKey(a.keyFile);
        if (!key) {
            QMessageBox::warning(this, windowTitle(), QString::fromStdString(key.error()));
            return;
        }
        result_.key = *key;
    }
    if (settings_ != nullptr) {
        rememberAgent(*settings_, a);
    }
    QDialog::accept();
}

}  // namespace activelight::console
