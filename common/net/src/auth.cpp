// HMAC-SHA256 challenge-response helpers on OpenSSL's libcrypto.
#include "activelight/net/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cstdio>
#include <cstdlib>

namespace activelight::net {

namespace {

// libcrypto failing on fixed-size inputs means a broken installation; no
// caller could continue authenticating safely.
[[noreturn]] void fail(const char* what)
{
    std::fprintf(stderr, "activelight: %s\n", what);
    std::abort();
}

}  // namespace

std::string makeNonce()
{
    std::string nonce(kNonceBytes, '\0');
    if (RAND_bytes(reinterpret_cast<unsigned char*>(nonce.data()), static_cast<int>(nonce.size())) != 1) {
        fail("the cryptographic random number generator failed");
    }
    return nonce;
}

std::string hmacSha256(std::string_view key, std::string_view message)
{
    // RFC 2104: a key longer than the hash's block size is replaced by its
    // hash. Doing it here keeps the int-sized key length OpenSSL takes small.
    constexpr std::size_t kSha256BlockBytes = 64;
    unsigned char hashedKey[EVP_MAX_MD_SIZE];
    unsigned int hashedKeyLength = 0;
    const unsigned char* keyData = reinterpret_cast<const unsigned char*>(key.data());
    std::size_t keyLength = key.size();
    if (keyLength > kSha256BlockBytes) {
        if (EVP_Digest(key.data(), key.size(), hashedKey, &hashedKeyLength, EVP_sha256(), nullptr) != 1) {
            fail("SHA-256 of the key failed in libcrypto");
        }
        keyData = hashedKey;
        keyLength = hashedKeyLength;
    }
    // HMAC rejects a null key pointer, which an empty string_view may carry.
    static const unsigned char kEmpty = 0;
    if (keyLength == 0) {
        keyData = &kEmpty;
    }
    std::string mac(EVP_MAX_MD_SIZE, '\0');
    unsigned int macLength = 0;
    if (HMAC(EVP_sha256(), keyData, static_cast<int>(keyLength),
             reinterpret_cast<const unsigned char*>(message.data()), message.size(),
             reinterpret_cast<unsigned char*>(mac.data()), &macLength) == nullptr) {
        fail("HMAC-SHA256 failed in libcrypto");
    }
    mac.resize(macLength);
    return mac;
}

bool constantTimeEquals(std::string_view a, std::string_view b)
{
    if (a.size() != b.size()) {
        return false;
    }
    if (a.empty()) {
        return true;
    }
    return CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

bool verifyHmacResponse(std::string_view key, std::string_view nonce, std::string_view response)
{
    return constantTimeEquals(hmacSha256(key, nonce), response);
}

std::string toHex(std::string_view bytes)
{
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string hex;
    hex.reserve(bytes.size() * 2);
    for (const char c : bytes) {
        const auto byte = static_cast<unsigned char>(c);
        hex.push_back(kDigits[byte >> 4U]);
        hex.push_back(kDigits[byte & 0x0FU]);
    }
    return hex;
}

}  // namespace activelight::net
