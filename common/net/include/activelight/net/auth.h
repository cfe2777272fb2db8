// Operator authentication by HMAC-SHA256 challenge-response: the agent sends a
// fresh nonce in its Hello, the console answers HMAC-SHA256(operator key, nonce)
// in Auth, the agent recomputes it and compares in constant time.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace activelight::net {

inline constexpr std::size_t kNonceBytes = 32;
inline constexpr std::size_t kHmacSha256Bytes = 32;

// kNonceBytes bytes from the operating system's cryptographic RNG (OpenSSL
// RAND_bytes). An RNG failure leaves no safe way to authenticate, so it
// aborts the process rather than returning a predictable nonce.
std::string makeNonce();

// HMAC-SHA256 of `message` under `key`: kHmacSha256Bytes raw bytes.
std::string hmacSha256(std::string_view key, std::string_view message);

// True when a and b are equal. Runs in time independent of the contents when
// the sizes match (sizes are not secret: every valid answer has 32 bytes).
bool constantTimeEquals(std::string_view a, std::string_view b);

// True when `response` is HMAC-SHA256(key, nonce); constant-time comparison.
bool verifyHmacResponse(std::string_view key, std::string_view nonce, std::string_view response);

// Lower-case hexadecimal of raw bytes (logs, test vectors).
std::string toHex(std::string_view bytes);

}  // namespace activelight::net
