// KnownAgents: the console's store of pinned agent certificate fingerprints.
#include "activelight/console/known_agents.h"

#include <QCryptographicHash>
#include <QRegularExpression>
#include <QSettings>
#include <QUrl>

namespace activelight::console {
namespace {

const QString kGroup = QStringLiteral("knownAgents");

// QSettings treats '/' and '\' in keys as separators; endpoints never hold
// them, but percent-encoding keeps any host text a single flat key.
QString settingsKey(const QString& endpoint)
{
    return QString::fromLatin1(QUrl::toPercentEncoding(endpoint, "[]:."));
}

}  // namespace

KnownAgents::KnownAgents(QSettings* settings) : settings_(settings) {}

QString KnownAgents::endpoint(const QString& host, quint16 port)
{
    const QString h = host.trimmed().toLower();
    return (h.contains(QLatin1Char(':')) && !h.startsWith(QLatin1Char('[')) ? QStringLiteral("[%1]").arg(h) : h) +
           QStringLiteral(":%1").arg(port);
}

QString KnownAgents::fingerprint(const QString& host, quint16 port) const
{
    const QString e = endpoint(host, port);
    if (settings_ == nullptr) {
        return memory_.value(e);
    }
    return settings_->value(kGroup + QLatin1Char('/') + settingsKey(e)).toString();
}

void KnownAgents::pin(const QString& host, quint16 port, const QString& fingerprint)
{
    const QString e = endpoint(host, port);
    if (settings_ == nullptr) {
        memory_.insert(e, fingerprint);
        return;
    }
    settings_->setValue(kGroup + QLatin1Char('/') + settingsKey(e), fingerprint);
    settings_->sync();
}

bool KnownAgents::forget(const QString& host, quint16 port)
{
    const QString e = endpoint(host, port);
    if (settings_ == nullptr) {
        return memory_.remove(e) > 0;
    }
    const QString key = kGroup + QLatin1Char('/') + settingsKey(e);
    if (!settings_->contains(key)) {
        return false;
    }
    settings_->remove(key);
    settings_->sync();
    return true;
}

QList<QPair<QString, QString>> KnownAgents::all() const
{
    QList<QPair<QString, QString>> out;
    if (settings_ == nullptr) {
        for (auto it = memory_.cbegin(); it != memory_.cend(); ++it) {
            out.append({it.key(), it.value()});
        }
        return out;
    }
    settings_->beginGroup(kGroup);
    QStringList keys = settings_->childKeys();
    keys.sort();
    for (const QString& k : keys) {
        out.append({QUrl::fromPercentEncoding(k.toLatin1()), settings_->value(k).toString()});
    }
    settings_->endGroup();
    return out;
}

QString formatFingerprint(const QByteArray& sha256)
{
    return QString::fromLatin1(sha256.toHex(':').toUpper());
}

QString certificateFingerprint(const QByteArray& der)
{
    return formatFingerprint(QCryptographicHash::hash(der, QCryptographicHash::Sha256));
}

Expected<QString> parseFingerprint(const QString& text)
{
    QString t = text.trimmed();
    static const QRegularExpression prefix(QStringLiteral("^(sha256 fingerprint=|sha256:)"),
                                           QRegularExpression::CaseInsensitiveOption);
    t.remove(prefix);
    t.remove(QLatin1Char(':'));
    static const QRegularExpression hex(QStringLiteral("^[0-9A-Fa-f]{64}$"));
    if (!hex.match(t).hasMatch()) {
        return Status::error("a certificate fingerprint is 64 hex digits (SHA-256), optionally in ':'-separated "
                             "pairs as activelight-agent --print-fingerprint prints it; got '" +
                             text.left(120).toStdString() + "'");
    }
    return formatFingerprint(QByteArray::fromHex(t.toLatin1()));
}

Expected<std::pair<QString, quint16>> parseEndpoint(const QString& text)
{
    static const QRegularExpression re(QStringLiteral("^(\\[[^\\]]+\\]|[^:\\[\\]]+):(\\d{1,5})$"));
    const QRegularExpressionMatch m = re.match(text.trimmed());
    const uint port = m.hasMatch() ? m.captured(2).toUInt() : 0;
    if (!m.hasMatch() || port < 1 || port > 65535) {
        return Status::error("expected HOST:PORT (or [IPV6]:PORT) with a port in [1, 65535], got '" +
                             text.left(120).toStdString() + "'");
    }
    QString host = m.captured(1);
    if (host.startsWith(QLatin1Char('['))) {
        host = host.mid(1, host.size() - 2);
    }
    return std::pair<QString, quint16>(host, static_cast<quint16>(port));
}

}  // namespace activelight::console
