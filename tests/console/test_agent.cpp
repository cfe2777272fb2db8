// TestAgent: protocol-speaking loopback server for the console tests.
#include "test_agent.h"

#include "activelight/net/auth.h"
#include "activelight/net/framing.h"

#include <QBuffer>
#include <QCryptographicHash>
#include <QDateTime>
#include <QDir>
#include <QFile>
#include <QHostAddress>
#include <QImage>
#include <QProcess>
#include <QSslCertificate>
#include <QSslConfiguration>
#include <QSslKey>
#include <QSslServer>
#include <QTemporaryDir>

#include <algorithm>
#include <map>

namespace activelight::console::test {

const TlsIdentity& testIdentity(int slot)
{
    static std::map<int, TlsIdentity> made;
    auto it = made.find(slot);
    if (it != made.end()) {
        return it->second;
    }
    TlsIdentity& id = made[slot];
    QTemporaryDir dir;
    const QString cert = dir.filePath(QStringLiteral("cert.pem"));
    const QString key = dir.filePath(QStringLiteral("key.pem"));
    QProcess openssl;
    openssl.start(QStringLiteral("openssl"),
                  {QStringLiteral("req"), QStringLiteral("-x509"), QStringLiteral("-newkey"), QStringLiteral("ec"),
                   QStringLiteral("-pkeyopt"), QStringLiteral("ec_paramgen_curve:P-256"), QStringLiteral("-nodes"),
                   QStringLiteral("-keyout"), key, QStringLiteral("-out"), cert, QStringLiteral("-days"),
                   QStringLiteral("2"), QStringLiteral("-subj"), QStringLiteral("/CN=test-agent-%1").arg(slot)});
    openssl.waitForFinished(30000);
    QFile c(cert);
    QFile k(key);
    if (c.open(QIODevice::ReadOnly) && k.open(QIODevice::ReadOnly)) {
        id.certificatePem = c.readAll();
        id.keyPem = k.readAll();
        const QSslCertificate parsed(id.certificatePem, QSsl::Pem);
        id.fingerprint = QString::fromLatin1(
            QCryptographicHash::hash(parsed.toDer(), QCryptographicHash::Sha256).toHex(':').toUpper());
    }
    return id;
}

TestAgent::TestAgent(QObject* parent) : QObject(parent) { config = makeConfig(); }

TestAgent::~TestAgent() { shutDown(); }

bool TestAgent::listen(quint16 port)
{
    server_ = std::make_unique<QTcpServer>();
    certificateSha256_.clear();
    connect(server_.get(), &QTcpServer::pendingConnectionAvailable, this, &TestAgent::onNewConnection);
    if (!server_->listen(QHostAddress::LocalHost, port)) {
        return false;
    }
    port_ = server_->serverPort();
    return true;
}

ConnectionSettings TestAgent::connectionSettings(const QString& operatorName) const
{
    ConnectionSettings s;
    s.host = QStringLiteral("127.0.0.1");
    s.port = port_;
    s.insecurePlaintext = certificateSha256_.empty();
    s.operatorName = operatorName;
    s.key = QByteArray::fromStdString(key);
    return s;
}

bool TestAgent::listenTls(const TlsIdentity& identity, quint16 port)
{
    const QSslCertificate cert(identity.certificatePem, QSsl::Pem);
    const QSslKey key(identity.keyPem, QSsl::Ec, QSsl::Pem);
    if (cert.isNull() || key.isNull()) {
        return false;
    }
    auto ssl = std::make_unique<QSslServer>();
    QSslConfiguration tls = QSslConfiguration::defaultConfiguration();
    tls.setLocalCertificate(cert);
    tls.setPrivateKey(key);
    tls.setPeerVerifyMode(QSslSocket::VerifyNone);
    ssl->setSslConfiguration(tls);
    server_ = std::move(ssl);
    certificateSha256_ = QCryptographicHash::hash(cert.toDer(), QCryptographicHash::Sha256).toStdString();
    connect(server_.get(), &QTcpServer::pendingConnectionAvailable, this, &TestAgent::onNewConnection);
    if (!server_->listen(QHostAddress::LocalHost, port)) {
        return false;
    }
    port_ = server_->serverPort();
    return true;
}

void TestAgent::shutDown()
{
    if (server_) {
        server_->close();
    }
    dropClients();
}

void TestAgent::dropClients()
{
    for (auto& c : clients_) {
        c->socket->disconnect(this);
        c->socket->abort();
        c->socket->deleteLater();
    }
    clients_.clear();
}

void TestAgent::onNewConnection()
{
    while (QTcpSocket* socket = server_ ? server_->nextPendingConnection() : nullptr) {
        auto client = std::make_unique<Client>();
        client->socket = socket;
        client->decoder = std::make_unique<net::FrameDecoder>(net::kConsoleToAgentMaxPayload);
        client->nonce = net::makeNonce();
        Client* raw = client.get();
        connect(socket, &QTcpSocket::readyRead, this, [this, raw] { onReadyRead(raw); });
        connect(socket, &QTcpSocket::disconnected, this, [this, raw] {
            auto it = std::find_if(clients_.begin(), clients_.end(), [raw](auto& c) { return c.get() == raw; });
            if (it != clients_.end()) {
                (*it)->socket->deleteLater();
                clients_.erase(it);
            }
        });
        clients_.push_back(std::move(client));
        proto::Envelope hello;
        hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
        hello.mutable_hello()->set_peer_name("test-agent");
        hello.mutable_hello()->set_rover_name(roverName);
        hello.mutable_hello()->set_auth_required(authRequired);
        if (authRequired) {
            hello.mutable_hello()->set_auth_nonce(raw->nonce);
        }
        sendTo(*raw, hello);
    }
}

void TestAgent::onReadyRead(Client* client)
{
    const QByteArray data = client->socket->readAll();
    if (!client->decoder->feed(data.constData(), static_cast<std::size_t>(data.size()))) {
        client->socket->abort();
        return;
    }
    while (auto payload = client->decoder->next()) {
        auto envelope = net::parseEnvelope(*payload);
        if (!envelope) {
            client->socket->abort();
            return;
        }
        received_.push_back(*envelope);
        handle(*client, *envelope);
    }
}

void TestAgent::handle(Client& client, const proto::Envelope& in)
{
    proto::Envelope out;
    switch (in.message_case()) {
    case proto::Envelope::kAuth: {
        const bool ok = net::verifyHmacResponse(key, client.nonce + certificateSha256_, in.auth().hmac_sha256());
        out.mutable_auth_result()->set_ok(ok);
        out.mutable_auth_result()->set_operator_name(in.auth().operator_name());
        if (!ok) {
            out.mutable_auth_result()->set_reason("bad key for operator " + in.auth().operator_name());
        }
        client.authed = ok;
        sendTo(client, out);
        return;
    }
    case proto::Envelope::kPing:
        out.mutable_pong()->set_console_time_us(in.ping().console_time_us());
        out.mutable_pong()->set_agent_time_us(
            static_cast<std::uint64_t>(QDateTime::currentMSecsSinceEpoch() * 1000 + clockSkewUs));
        sendTo(client, out);
        return;
    case proto::Envelope::kControlRequest:
        out.mutable_control_state()->set_you_control(in.control_request().take() && grantControl);
        out.mutable_control_state()->set_controller(in.control_request().take() && grantControl ? "tester" : "");
        out.mutable_control_state()->set_watchers(static_cast<std::uint32_t>(clients_.size()));
        sendTo(client, out);
        return;
    case proto::Envelope::kConfigGet:
        *out.mutable_config_state() = config;
        sendTo(client, out);
        return;
    case proto::Envelope::kConfigSet:
        handleConfigSet(client, in.config_set());
        return;
    case proto::Envelope::kRecordStart:
        out.mutable_record_state()->set_recording(true);
        out.mutable_record_state()->set_clip_name(in.record_start().name().empty() ? "clip-0001" : in.record_start().name());
        sendTo(client, out);
        return;
    case proto::Envelope::kRecordStop:
        out.mutable_record_state()->set_recording(false);
        out.mutable_record_state()->set_clip_name("clip-0001");
        out.mutable_record_state()->set_duration_s(2.5);
        out.mutable_record_state()->set_frames(75);
        sendTo(client, out);
        return;
    default:
        return;
    }
}

void TestAgent::handleConfigSet(Client& client, const proto::ConfigSet& set)
{
    proto::Envelope out;
    auto* result = out.mutable_config_result();
    result->set_request_id(set.request_id());
    for (const auto& v : set.values()) {
        if (mustBeOdd.count(v.name()) != 0 && v.int_value() % 2 == 0) {
            auto* e = result->add_errors();
            e->set_name(v.name());
            e->set_message("must be odd");
        }
    }
    result->set_ok(result->errors_size() == 0);
    if (result->ok()) {
        for (const auto& v : set.values()) {
            for (auto& current : *config.mutable_values()) {
                if (current.name() == v.name()) {
                    current = v;
                }
            }
        }
        config.set_revision(config.revision() + 1);
    }
    result->set_revision(config.revision());
    sendTo(client, out);
}

void TestAgent::sendTo(Client& client, const proto::Envelope& envelope)
{
    proto::Envelope e = envelope;
    e.set_sequence(++sequence_);
    std::string frame;
    if (net::appendEnvelope(frame, e, net::kAgentToConsoleMaxPayload)) {
        client.socket->write(frame.data(), static_cast<qint64>(frame.size()));
    }
}

void TestAgent::send(const proto::Envelope& envelope)
{
    for (auto& c : clients_) {
        sendTo(*c, envelope);
    }
}

void TestAgent::sendRaw(const QByteArray& bytes)
{
    for (auto& c : clients_) {
        c->socket->write(bytes);
    }
}

void TestAgent::sendBundle(const proto::FrameBundle& bundle)
{
    proto::Envelope e;
    *e.mutable_frame_bundle() = bundle;
    send(e);
}

int TestAgent::count(proto::Envelope::MessageCase which) const
{
    return static_cast<int>(std::count_if(received_.begin(), received_.end(),
                                          [which](const proto::Envelope& e) { return e.message_case() == which; }));
}

std::vector<proto::Envelope> TestAgent::all(proto::Envelope::MessageCase which) const
{
    std::vector<proto::Envelope> out;
    std::copy_if(received_.begin(), received_.end(), std::back_inserter(out),
                 [which](const proto::Envelope& e) { return e.message_case() == which; });
    return out;
}

std::string makeJpeg(int width, int height, QColor colour)
{
    QImage image(width, height, QImage::Format_RGB32);
    image.fill(colour);
    QByteArray bytes;
    QBuffer buffer(&bytes);
    buffer.open(QIODevice::WriteOnly);
    image.save(&buffer, "JPG", 90);
    return bytes.toStdString();
}

proto::FrameBundle makeBundle(std::uint64_t frameIndex, bool obstacle)
{
    proto::FrameBundle b;
    b.set_frame_index(frameIndex);
    b.set_capture_time_us(static_cast<std::uint64_t>(QDateTime::currentMSecsSinceEpoch() * 1000 - 20'000));
    b.set_width(320);
    b.set_height(240);
    b.set_live_jpeg(makeJpeg(320, 240, QColor(120, 120, 120)));
    b.set_subtracted_jpeg(makeJpeg(320, 240, QColor(10, 10, 10)));
    auto* d = b.mutable_detection();
    d->set_frame_index(frameIndex);
    d->set_detector("lattice");
    d->set_ready(true);
    d->set_detect_ms(1.5);
    d->set_confidence(obstacle ? 0.9f : 0.1f);
    auto* grid = d->mutable_dots();
    grid->set_rows(3);
    grid->set_cols(3);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            grid->add_ref_x(100.0f + 60.0f * c);
            grid->add_ref_y(80.0f + 40.0f * r);
            grid->add_x(100.0f + 60.0f * c + (obstacle && c == 0 ? 5.0f : 0.0f));
            grid->add_y(80.0f + 40.0f * r);
            grid->add_state(proto::DOT_STATE_FOUND);
            grid->add_height(0.0f);
            grid->add_hazard(obstacle && c == 0);
        }
    }
    d->mutable_pose()->mutable_center()->set_x(160);
    d->mutable_pose()->mutable_center()->set_y(120);
    d->mutable_pose()->set_width(140);
    d->mutable_pose()->set_height(100);
    if (obstacle) {
        d->set_obstacle(true);
        d->set_kind(proto::OBSTACLE_KIND_POSITIVE);
        d->set_side("left");
        d->set_has_distance(true);
        d->set_distance_m(2.4f);
        auto* r = d->add_regions();
        r->set_x(90);
        r->set_y(70);
        r->set_width(25);
        r->set_height(100);
    }
    return b;
}

proto::ConfigState makeConfig()
{
    proto::ConfigState s;
    s.set_revision(1);
    auto add = [&s](const char* name, const char* group, proto::ParamType type, double lo, double hi, double step) {
        auto* d = s.add_descriptors();
        d->set_name(name);
        d->set_group(group);
        d->set_label(name);
        d->set_type(type);
        d->set_min(lo);
        d->set_max(hi);
        d->set_step(step);
        return d;
    };
    auto* method = add("detector.method", "Detector", proto::PARAM_TYPE_ENUM, 0, 0, 0);
    for (const char* c : {"lattice", "camshift", "flow", "boundary", "template"}) {
        method->add_choices(c);
    }
    add("segment.hsv.hue_low", "Segmentation", proto::PARAM_TYPE_DOUBLE, 0, 179, 1);
    add("segment.adaptive.block_size", "Segmentation", proto::PARAM_TYPE_INT, 3, 99, 1);
    add("detector.lattice.enabled_rules", "Detector", proto::PARAM_TYPE_BOOL, 0, 1, 1);
    auto value = [&s](const char* name) {
        auto* v = s.add_values();
        v->set_name(name);
        return v;
    };
    value("detector.method")->set_string_value("lattice");
    value("segment.hsv.hue_low")->set_double_value(170);
    value("segment.adaptive.block_size")->set_int_value(11);
    value("detector.lattice.enabled_rules")->set_bool_value(true);
    return s;
}

}  // namespace activelight::console::test
