// Length-prefixed framing of serialized Envelopes and the bounded Envelope parser.
#include "activelight/net/framing.h"

#include <google/protobuf/io/coded_stream.h>

#include <algorithm>
#include <climits>
#include <cstring>

namespace activelight::net {

namespace {

void putBigEndian32(char* out, std::uint32_t value)
{
    out[0] = static_cast<char>((value >> 24U) & 0xFFU);
    out[1] = static_cast<char>((value >> 16U) & 0xFFU);
    out[2] = static_cast<char>((value >> 8U) & 0xFFU);
    out[3] = static_cast<char>(value & 0xFFU);
}

std::uint32_t getBigEndian32(const char* in)
{
    const auto byte = [in](int i) { return static_cast<std::uint32_t>(static_cast<unsigned char>(in[i])); };
    return (byte(0) << 24U) | (byte(1) << 16U) | (byte(2) << 8U) | byte(3);
}

Status checkPayloadSize(std::size_t size, std::size_t maxPayload)
{
    if (size == 0) {
        return Status::error("frame payload is empty (a frame carries at least one byte)");
    }
    if (size > maxPayload) {
        return Status::error("frame payload of " + std::to_string(size) +
                             " bytes exceeds the limit of " + std::to_string(maxPayload) + " bytes");
    }
    if (size > UINT32_MAX) {
        return Status::error("frame payload of " + std::to_string(size) +
                             " bytes does not fit the 4-byte length prefix");
    }
    return Status::ok();
}

// First allocation for a payload: small messages (drive, heartbeat, config)
// fit at once; larger ones double from here.
constexpr std::size_t kInitialPayloadCapacity = 4096;

// Makes room for `needed` payload bytes of a frame announcing `expected`.
// Nothing is reserved for the announced length up front: the buffer doubles
// as bytes arrive and its last step stops at the announced length, so the
// capacity is at most twice the bytes held (or the first 4 KiB) and about
// the frame's size once it is complete. std::string::reserve may round a
// request up to twice the old capacity, hence the fresh string.
void growPayload(std::string& payload, std::size_t needed, std::size_t expected)
{
    if (needed <= payload.capacity()) {
        return;
    }
    const std::size_t wanted = std::max({needed, 2 * payload.capacity(), kInitialPayloadCapacity});
    std::string grown;
    grown.reserve(std::min(expected, wanted));
    grown.append(payload);
    payload.swap(grown);
}

}  // namespace

Status appendFrame(std::string& out, std::string_view payload, std::size_t maxPayload)
{
    if (Status status = checkPayloadSize(payload.size(), maxPayload); !status) {
        return status;
    }
    char header[kFrameHeaderBytes];
    putBigEndian32(header, static_cast<std::uint32_t>(payload.size()));
    out.append(header, kFrameHeaderBytes);
    out.append(payload);
    return Status::ok();
}

FrameDecoder::FrameDecoder(std::size_t maxPayload) : maxPayload_(maxPayload) {}

std::size_t FrameDecoder::partialBytes() const
{
    // Once the header is complete its bytes still belong to the partial frame.
    return expected_ ? kFrameHeaderBytes + payload_.size() : headerFill_;
}

Status FrameDecoder::feed(const char* data, std::size_t size)
{
    if (failed_) {
        return Status::error("frame decoder already failed; the connection must be closed");
    }
    std::size_t pos = 0;
    while (pos < size) {
        if (!expected_) {
            const std::size_t take = std::min(kFrameHeaderBytes - headerFill_, size - pos);
            std::memcpy(header_ + headerFill_, data + pos, take);
            headerFill_ += take;
            pos += take;
            if (headerFill_ < kFrameHeaderBytes) {
                break;
            }
            const std::size_t length = getBigEndian32(header_);
            // Checked before any payload byte is stored: a hostile header
            // cannot make us hold more than maxPayload_.
            if (Status status = checkPayloadSize(length, maxPayload_); !status) {
                failed_ = true;
                headerFill_ = 0;
                return Status::error("bad frame header: " + status.message());
            }
            expected_ = length;
            headerFill_ = 0;
            payload_.clear();
            continue;
        }
        const std::size_t take = std::min(*expected_ - payload_.size(), size - pos);
        growPayload(payload_, payload_.size() + take, *expected_);
        payload_.append(data + pos, take);
        pos += take;
        if (payload_.size() == *expected_) {
            ready_.push_back(std::move(payload_));
            payload_ = std::string();
            expected_.reset();
        }
    }
    return Status::ok();
}

std::optional<std::string> FrameDecoder::next()
{
    if (ready_.empty()) {
        return std::nullopt;
    }
    std::string payload = std::move(ready_.front());
    ready_.pop_front();
    return payload;
}

Status appendEnvelope(std::string& out, const proto::Envelope& envelope, std::size_t maxPayload)
{
    const std::size_t size = envelope.ByteSizeLong();
    if (Status status = checkPayloadSize(size, maxPayload); !status) {
        return Status::error("cannot send envelope: " + status.message());
    }
    const std::size_t start = out.size();
    out.resize(start + kFrameHeaderBytes + size);
    putBigEndian32(out.data() + start, static_cast<std::uint32_t>(size));
    auto* body = reinterpret_cast<std::uint8_t*>(out.data() + start + kFrameHeaderBytes);
    if (!envelope.SerializeWithCachedSizesToArray(body)) {
        out.resize(start);
        return Status::error("cannot send envelope: serialization failed");
    }
    return Status::ok();
}

Expected<proto::Envelope> parseEnvelope(std::string_view payload)
{
    if (payload.empty()) {
        return Status::error("envelope payload is empty");
    }
    if (payload.size() > static_cast<std::size_t>(INT_MAX)) {
        return Status::error("envelope payload of " + std::to_string(payload.size()) +
                             " bytes is too large to parse");
    }
    google::protobuf::io::CodedInputStream input(
        reinterpret_cast<const std::uint8_t*>(payload.data()), static_cast<int>(payload.size()));
    input.SetTotalBytesLimit(static_cast<int>(payload.size()));
    input.SetRecursionLimit(kEnvelopeRecursionLimit);
    proto::Envelope envelope;
    if (!envelope.MergeFromCodedStream(&input)) {
        return Status::error("envelope payload of " + std::to_string(payload.size()) +
                             " bytes is not a valid activelight.proto.Envelope");
    }
    if (!input.ConsumedEntireMessage() || input.CurrentPosition() != static_cast<int>(payload.size())) {
        return Status::error("envelope payload has trailing bytes after the message");
    }
    if (envelope.message_case() == proto::Envelope::MESSAGE_NOT_SET) {
        return Status::error("envelope carries no message (its oneof is empty)");
    }
    return envelope;
}

}  // namespace activelight::net
