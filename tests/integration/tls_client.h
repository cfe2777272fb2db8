// The integration tests' console client over TLS: OpenSSL on the blocking
// socket of itest::Client, certificate not verified but its SHA-256 exposed
// (as the console pins it) and bound into the operator HMAC.
#pragma once

#include "process_fixture.h"

#include <string>

struct ssl_ctx_st;
struct ssl_st;

namespace activelight::itest {

class TlsClient final : public Client {
public:
    TlsClient();
    ~TlsClient() override;
    // TCP connect (retried until `timeout`), then the TLS handshake; false if either fails.
    bool connect(int port, std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) override;
    void close() override;

    // "AB:CD:..." SHA-256 of the agent's certificate, as the agent logs it.
    const std::string& fingerprint() const { return fingerprint_; }
    // "TLSv1.3" or "TLSv1.2".
    const std::string& protocol() const { return protocol_; }
    const std::string& handshakeError() const { return error_; }
    // Off: authenticate as a plaintext console would (HMAC over the nonce only).
    void setBindChannel(bool bind) { bind_ = bind; }

protected:
    long writeSome(const char* data, std::size_t size) override;
    long readSome(char* data, std::size_t size) override;
    bool hasBufferedInput() const override;
    std::string channelBinding() const override { return bind_ ? certificateSha256_ : std::string(); }

private:
    ssl_ctx_st* ctx_ = nullptr;
    ssl_st* ssl_ = nullptr;
    std::string fingerprint_;
    std::string certificateSha256_;
    std::string protocol_;
    std::string error_;
    bool bind_ = true;
};

}  // namespace activelight::itest
