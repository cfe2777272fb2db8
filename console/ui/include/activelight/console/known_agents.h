// Pinned agent certificates, trust on first use like SSH's known_hosts: one
// SHA-256 fingerprint per agent host:port, kept in the console's settings
// (group "knownAgents") or in memory only. See docs/security.md.
#pragma once

#include "activelight/base/status.h"

#include <QByteArray>
#include <QList>
#include <QMap>
#include <QPair>
#include <QString>

#include <utility>

class QSettings;

namespace activelight::console {

class KnownAgents final {
public:
    // nullptr: pins live as long as this object (tests, --settings-less tools).
    explicit KnownAgents(QSettings* settings = nullptr);

    // The pinned fingerprint ("AB:CD:..."), empty when this agent was never seen.
    QString fingerprint(const QString& host, quint16 port) const;
    void pin(const QString& host, quint16 port, const QString& fingerprint);
    // Removes the pin; false when there was none.
    bool forget(const QString& host, quint16 port);
    // ("host:port", fingerprint) for every pinned agent, sorted by endpoint.
    QList<QPair<QString, QString>> all() const;

    // "host:port" ("[v6]:port" for IPv6), host in lower case: the key of a pin.
    static QString endpoint(const QString& host, quint16 port);

private:
    QSettings* settings_;
    QMap<QString, QString> memory_;  // used when settings_ is null
};

// Upper-case hex pairs joined by ':' (as `openssl x509 -fingerprint -sha256` prints).
QString formatFingerprint(const QByteArray& sha256);
// SHA-256 of a DER certificate, formatted.
QString certificateFingerprint(const QByteArray& der);
// Accepts 64 hex digits with or without ':' separators, any case, with an
// optional "SHA256:" or "sha256 Fingerprint=" prefix; returns the formatted form.
Expected<QString> parseFingerprint(const QString& text);
// "HOST:PORT" or "[IPV6]:PORT" with a port in [1, 65535].
Expected<std::pair<QString, quint16>> parseEndpoint(const QString& text);

}  // namespace activelight::console
