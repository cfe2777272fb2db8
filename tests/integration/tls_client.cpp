// TlsClient: OpenSSL client over the fixture's blocking TCP socket.
#include "tls_client.h"

#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <csignal>

namespace activelight::itest {

TlsClient::TlsClient()
{
    ctx_ = SSL_CTX_new(TLS_client_method());
    SSL_CTX_set_min_proto_version(ctx_, TLS1_2_VERSION);
    // Self-signed agent certificate: trust comes from comparing its fingerprint.
    SSL_CTX_set_verify(ctx_, SSL_VERIFY_NONE, nullptr);
    // OpenSSL writes records with write(): a peer that closed the connection
    // (an agent refusing a blocked address) must give EPIPE, not kill the test.
    std::signal(SIGPIPE, SIG_IGN);
}

TlsClient::~TlsClient()
{
    close();
    SSL_CTX_free(ctx_);
}

bool TlsClient::connect(int port, std::chrono::milliseconds timeout)
{
    if (!Client::connect(port, timeout)) {
        return false;
    }
    // Bounds the blocking handshake and every later record read.
    timeval tv{10, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ssl_ = SSL_new(ctx_);
    SSL_set_fd(ssl_, fd_);
    if (SSL_connect(ssl_) != 1) {
        char text[256];
        ERR_error_string_n(ERR_get_error(), text, sizeof text);
        error_ = text;
        close();
        return false;
    }
    protocol_ = SSL_get_version(ssl_);
    X509* cert = SSL_get1_peer_certificate(ssl_);
    if (cert != nullptr) {
        unsigned char* der = nullptr;
        const int len = i2d_X509(cert, &der);
        unsigned char digest[32];
        unsigned int n = 0;
        EVP_Digest(der, static_cast<std::size_t>(len), digest, &n, EVP_sha256(), nullptr);
        certificateSha256_.assign(reinterpret_cast<const char*>(digest), n);
        static const char* hex = "0123456789ABCDEF";
        for (unsigned int i = 0; i < n; ++i) {
            fingerprint_ += (i ? ":" : "") + std::string{hex[digest[i] >> 4], hex[digest[i] & 15]};
        }
        OPENSSL_free(der);
        X509_free(cert);
    }
    return true;
}

void TlsClient::close()
{
    if (ssl_ != nullptr) {
        SSL_shutdown(ssl_);
        SSL_free(ssl_);
        ssl_ = nullptr;
    }
    Client::close();
}

long TlsClient::writeSome(const char* data, std::size_t size)
{
    std::size_t written = 0;
    if (ssl_ == nullptr || SSL_write_ex(ssl_, data, size, &written) != 1) {
        return -1;
    }
    return static_cast<long>(written);
}

long TlsClient::readSome(char* data, std::size_t size)
{
    std::size_t got = 0;
    if (ssl_ == nullptr || SSL_read_ex(ssl_, data, size, &got) != 1) {
        return -1;  // closed, TLS alert or the receive timeout
    }
    return static_cast<long>(got);
}

bool TlsClient::hasBufferedInput() const { return ssl_ != nullptr && SSL_pending(ssl_) > 0; }

}  // namespace activelight::itest
