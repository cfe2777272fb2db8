// MERLIN serial link over Qt SerialPort with reconnection.
#include "activelight/agent/merlin/link.h"

#include <spdlog/spdlog.h>

namespace activelight::agent::merlin {

namespace {
constexpr int kInterByteTimeoutMs = 20;
// A serial port nobody reads must not grow the write buffer without bound.
constexpr qint64 kMaxQueuedBytes = 4096;
constexpr qint64 kReadChunk = 512;
}  // namespace

MerlinLink::MerlinLink(MerlinConfig config, const Clock& clock, QObject* parent)
    : QObject(parent), config_(std::move(config)), clock_(clock)
{
    reopenTimer_.setSingleShot(true);
    connect(&reopenTimer_, &QTimer::timeout, this, &MerlinLink::tryOpen);
    interByteTimer_.setSingleShot(true);
    connect(&interByteTimer_, &QTimer::timeout, this, [this] {
        for (const Packet& packet : parser_.abandonPartial()) {
            handle(packet);
        }
    });
}

MerlinLink::~MerlinLink() = default;

void MerlinLink::start()
{
    if (config_.device.empty()) {
        lastError_ = "no serial device configured (merlin.device)";
        return;
    }
    tryOpen();
}

void MerlinLink::tryOpen()
{
    port_ = std::make_unique<QSerialPort>();
    port_->setPortName(QString::fromStdString(config_.device));
    port_->setBaudRate(config_.baud);
    port_->setDataBits(QSerialPort::Data8);
    port_->setParity(QSerialPort::NoParity);
    port_->setStopBits(QSerialPort::OneStop);
    port_->setFlowControl(QSerialPort::NoFlowControl);
    port_->setReadBufferSize(4096);
    if (!port_->open(QIODevice::ReadWrite)) {
        const std::string why = port_->errorString().toStdString();
        if (why != lastError_) {
            spdlog::warn("merlin: cannot open {}: {} (retrying every {} ms)", config_.device, why,
                         config_.reconnectMs);
        }
        lastError_ = why;
        port_.reset();
        reopenTimer_.start(config_.reconnectMs);
        return;
    }
    spdlog::info("merlin: opened {} at {} baud", config_.device, config_.baud);
    ++reconnects_;
    lastError_.clear();
    parser_.reset();
    connect(port_.get(), &QSerialPort::readyRead, this, &MerlinLink::onReadyRead);
    connect(port_.get(), &QSerialPort::errorOccurred, this, &MerlinLink::onError);
    emit stateChanged();
}

void MerlinLink::closePort(const std::string& why)
{
    if (!port_) {
        return;
    }
    spdlog::warn("merlin: {} closed: {}", config_.device, why);
    lastError_ = why;
    port_->disconnect(this);
    port_->close();
    port_.release()->deleteLater();
    interByteTimer_.stop();
    reopenTimer_.start(config_.reconnectMs);
    emit stateChanged();
}

void MerlinLink::onError(QSerialPort::SerialPortError error)
{
    if (error == QSerialPort::NoError || error == QSerialPort::TimeoutError) {
        return;
    }
    closePort(port_ ? port_->errorString().toStdString() : "serial error");
}

void MerlinLink::onReadyRead()
{
    char buf[kReadChunk];
    while (port_ && port_->bytesAvailable() > 0) {
        const qint64 n = port_->read(buf, kReadChunk);
        if (n <= 0) {
            break;
        }
        for (const Packet& packet : parser_.feed(std::string_view(buf, static_cast<std::size_t>(n)))) {
            handle(packet);
        }
    }
    if (parser_.pendingBytes() > 0) {
        interByteTimer_.start(kInterByteTimeoutMs);
    } else {
        interByteTimer_.stop();
    }
}

void MerlinLink::handle(const Packet& packet)
{
    if (packet.type != PacketType::Telemetry) {
        return;  // the C167 sends nothing else
    }
    const auto telemetry = decodeTelemetryPayload(packet.payload);
    if (!telemetry) {
        return;
    }
    telemetry_ = *telemetry;
    const LinkState before = state();
    lastTelemetryUs_ = clock_.nowUs();
    emit telemetryReceived(*telemetry);
    if (before != LinkState::Up) {
        spdlog::info("merlin: link up (telemetry from the C167)");
        emit stateChanged();
    }
}

LinkState MerlinLink::state() const
{
    if (!port_ || !port_->isOpen()) {
        return LinkState::Down;
    }
    const bool fresh = lastTelemetryUs_ != 0 &&
                       clock_.nowUs() - lastTelemetryUs_ <=
                           static_cast<std::int64_t>(config_.telemetryTimeoutMs) * 1000;
    return fresh ? LinkState::Up : LinkState::Connecting;
}

void MerlinLink::sendOutput(double speedMps, double steeringRad)
{
    const LinkState now = state();
    if (now != lastReported_) {
        lastReported_ = now;
        emit stateChanged();
    }
    if (!port_ || !port_->isOpen()) {
        return;
    }
    const bool motion = speedMps != 0.0 || steeringRad != 0.0;
    std::string packet;
    if (motion) {
        packet = encodeDrive(++txSequence_, {speedMps, steeringRad});
    } else if (lastWasMotion_) {
        packet = encodeStop(++txSequence_);
    } else {
        packet = encodeHeartbeat(++txSequence_);
    }
    lastWasMotion_ = motion;
    if (port_->bytesToWrite() > kMaxQueuedBytes) {
        // Stale setpoints are worse than none: drop what the line could not take.
        port_->clear(QSerialPort::Output);
    }
    port_->write(packet.data(), static_cast<qint64>(packet.size()));
    ++packetsSent_;
}

void MerlinLink::flush(int timeoutMs)
{
    if (port_ && port_->isOpen()) {
        port_->waitForBytesWritten(timeoutMs);
    }
}

}  // namespace activelight::agent::merlin
