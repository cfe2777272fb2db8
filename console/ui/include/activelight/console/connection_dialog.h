// Connect dialog (host, port, operator, key) with the recently used agents,
// and loading of operator key files.
#pragma once

#include "activelight/base/status.h"
#include "activelight/console/agent_connection.h"

#include <QDialog>
#include <QSettings>

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;

namespace activelight::console {

// One remembered agent. The key itself is never stored, only its file.
struct RecentAgent {
    QString host;
    quint16 port = 0;
    QString operatorName;
    QString keyFile;
    bool insecurePlaintext = false;  // development agent without TLS on this machine
    QString label() const;
};

QList<RecentAgent> loadRecentAgents(QSettings& settings);
// Puts `agent` first, removes duplicates, keeps the 10 most recent.
void rememberAgent(QSettings& settings, const RecentAgent& agent);

// An operator key is written as hexadecimal digits, exactly as in the agent's
// config (server.operators[].key); whitespace is ignored. Returns the raw key
// bytes, or an error when the text is not hex or shorter than 16 bytes.
Expected<QByteArray> parseOperatorKey(const QByteArray& hexText);
// Reads and parses a key file; errors name the file (missing, > 4 KiB, not hex).
Expected<QByteArray> loadOperatorKey(const QString& path);

class ConnectionDialog final : public QDialog {
    Q_OBJECT
public:
    ConnectionDialog(QSettings* settings, const RecentAgent& initial, QWidget* parent = nullptr);

    // Valid after exec() == Accepted.
    ConnectionSettings connectionSettings() const { return result_; }
    RecentAgent recentAgent() const;

    void accept() override;

private:
    void fill(const RecentAgent& agent);
    void refreshPin();

    QSettings* settings_;
    QList<RecentAgent> recent_;
    QComboBox* recentBox_ = nullptr;
    QLineEdit* host_ = nullptr;
    QSpinBox* port_ = nullptr;
    QLineEdit* operator_ = nullptr;
    QLineEdit* keyFile_ = nullptr;
    QLineEdit* key_ = nullptr;
    QCheckBox* plaintext_ = nullptr;
    QLabel* pin_ = nullptr;
    QPushButton* forget_ = nullptr;
    QLineEdit* expectedFingerprint_ = nullptr;  // optional pre-pinning
    ConnectionSettings result_;
};

}  // namespace activelight::console
