// A stand-in activelight-agent for the console tests: a QTcpServer (or a
// QSslServer with a self-signed certificate) on 127.0.0.1, port chosen by the
// OS, speaking the real framing and schema.
#pragma once

#include "activelight.pb.h"
#include "activelight/console/agent_connection.h"

#include <QByteArray>
#include <QObject>
#include <QTcpServer>
#include <QTcpSocket>

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace activelight::net {
class FrameDecoder;
}

namespace activelight::console::test {

// A self-signed EC P-256 certificate and key made by the openssl tool, and
// its "AB:CD:..." SHA-256 fingerprint.
struct TlsIdentity {
    QByteArray certificatePem;
    QByteArray keyPem;
    QString fingerprint;
};
// Created once per `slot` (0, 1, ...) per test run: different slots differ.
const TlsIdentity& testIdentity(int slot = 0);

class TestAgent final : public QObject {
    Q_OBJECT
public:
    explicit TestAgent(QObject* parent = nullptr);
    ~TestAgent() override;

    // Listens on 127.0.0.1; port 0 = any free port. Returns false on failure.
    bool listen(quint16 port = 0);
    // Same over TLS with `identity` (testIdentity()); the operator HMAC then
    // covers the certificate's SHA-256 as with the real agent.
    bool listenTls(const TlsIdentity& identity, quint16 port = 0);
    quint16 port() const { return port_; }
    // What a console needs to reach this agent: 127.0.0.1 and its port,
    // plaintext unless it listens with TLS, operator `operatorName` with the
    // key the agent accepts (change `key` afterwards to test a wrong one).
    ConnectionSettings connectionSettings(const QString& operatorName = QStringLiteral("ada")) const;
    // Stops listening and drops every client (an agent restart's first half).
    void shutDown();
    // Drops clients but keeps listening.
    void dropClients();
    int clientCount() const { return static_cast<int>(clients_.size()); }

    void send(const proto::Envelope& envelope);
    void sendRaw(const QByteArray& bytes);
    void sendBundle(const proto::FrameBundle& bundle);

    // Everything the console sent, in order.
    const std::vector<proto::Envelope>& received() const { return received_; }
    int count(proto::Envelope::MessageCase which) const;
    std::vector<proto::Envelope> all(proto::Envelope::MessageCase which) const;
    void clearReceived() { received_.clear(); }

    // Behaviour knobs.
    bool authRequired = false;
    std::string key;                  // operator key the agent accepts
    std::string roverName = "test-rover";
    bool grantControl = true;         // ControlRequest{take} is granted
    std::int64_t clockSkewUs = 0;     // added to the agent clock in Pong
    proto::ConfigState config;        // descriptors and values served on ConfigGet
    // Parameter names whose even values are rejected with "must be odd".
    std::set<std::string> mustBeOdd;

private:
    struct Client {
        QTcpSocket* socket;
        std::unique_ptr<net::FrameDecoder> decoder;
        std::string nonce;
        bool authed = false;
    };
    void onNewConnection();
    void onReadyRead(Client* client);
    void handle(Client& client, const proto::Envelope& envelope);
    void sendTo(Client& client, const proto::Envelope& envelope);
    void handleConfigSet(Client& client, const proto::ConfigSet& set);

    std::unique_ptr<QTcpServer> server_;
    std::string certificateSha256_;  // empty on plaintext
    quint16 port_ = 0;
    std::vector<std::unique_ptr<Client>> clients_;
    std::vector<proto::Envelope> received_;
    std::uint64_t sequence_ = 0;
};

// A JPEG of a uniform colour, w x h pixels.
std::string makeJpeg(int width, int height, QColor colour);

// A 320x240 bundle with a 3x3 dot grid, a pattern pose and, when obstacle,
// one positive obstacle on the left 2.4 m ahead.
proto::FrameBundle makeBundle(std::uint64_t frameIndex, bool obstacle);

// Three groups of parameters like the agent's: a method enum, HSV hue
// (double), adaptive block size (int) and a bool.
proto::ConfigState makeConfig();

}  // namespace activelight::console::test
