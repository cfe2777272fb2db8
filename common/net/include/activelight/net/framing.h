// Length-prefixed message framing over a byte stream (TCP, TLS): each frame is
// a 4-byte big-endian payload length followed by the payload (one serialized
// activelight.proto.Envelope). Limits are checked before anything is allocated.
#pragma once

#include "activelight/base/status.h"

#include "activelight.pb.h"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

namespace activelight::net {

inline constexpr std::size_t kFrameHeaderBytes = 4;
// Hard per-direction payload limits (bytes).
inline constexpr std::size_t kConsoleToAgentMaxPayload = 64 * 1024;
inline constexpr std::size_t kAgentToConsoleMaxPayload = 8 * 1024 * 1024;

// Appends one frame (header + payload) to `out`. The payload must be
// non-empty and at most `maxPayload` bytes.
Status appendFrame(std::string& out, std::string_view payload, std::size_t maxPayload);

// Incremental decoder: accepts data split at any byte boundary.
// After an error (zero length, oversize) the stream cannot be resynchronised:
// the decoder stays failed and the connection must be closed.
// Memory follows the bytes that arrived, not the length a header announces:
// the partial payload's buffer starts at 4 KiB (or the announced length, if
// smaller) and doubles as bytes come in, its last step stopping at the
// announced length, so a peer cannot make the decoder allocate megabytes by
// sending a 4-byte header.
class FrameDecoder {
public:
    explicit FrameDecoder(std::size_t maxPayload);

    // Consumes bytes. Returns an error when a header announces a zero or
    // oversize payload; bytes after the error are ignored.
    Status feed(const char* data, std::size_t size);
    Status feed(std::string_view data) { return feed(data.data(), data.size()); }

    // The next complete payload, if any, in arrival order.
    std::optional<std::string> next();

    bool failed() const { return failed_; }
    // Bytes of a partial frame held (header or payload).
    std::size_t partialBytes() const;
    // Bytes allocated for the partial payload (its buffer's capacity).
    std::size_t partialCapacity() const { return payload_.capacity(); }
    // Complete payloads waiting in next().
    std::size_t pendingFrames() const { return ready_.size(); }
    std::size_t maxPayload() const { return maxPayload_; }

private:
    std::size_t maxPayload_;
    bool failed_ = false;
    char header_[kFrameHeaderBytes] = {};
    std::size_t headerFill_ = 0;
    std::optional<std::size_t> expected_;  // payload length of the frame being read
    std::string payload_;
    std::deque<std::string> ready_;
};

// Serializes an Envelope and appends it as one frame.
Status appendEnvelope(std::string& out, const proto::Envelope& envelope, std::size_t maxPayload);

// Nesting depth accepted by parseEnvelope (the schema nests a few levels).
inline constexpr int kEnvelopeRecursionLimit = 32;

// Parses one payload; an error names the problem (empty, unparsable, trailing
// bytes, empty oneof). The parse is bounded by the payload size and
// kEnvelopeRecursionLimit.
Expected<proto::Envelope> parseEnvelope(std::string_view payload);

}  // namespace activelight::net
