// The agent's TLS identity: a self-signed ECDSA P-256 certificate and its
// private key, generated with OpenSSL on first start in a state folder and
// reused afterwards, so consoles can pin its SHA-256 fingerprint (docs/security.md).
#pragma once

#include "activelight/base/status.h"

#include <string>

namespace activelight::agent {

struct TlsIdentity {
    std::string certificatePem;
    std::string privateKeyPem;
    std::string certificateDer;
    std::string fingerprint;   // SHA-256 of the DER certificate, "AB:CD:...:EF" (95 characters)
    std::string certPath;
    std::string keyPath;
    std::string notAfter;      // expiry, as OpenSSL prints it
    bool generated = false;    // created by this call (first start or after removal)
};

inline constexpr const char* kTlsCertFile = "agent-cert.pem";
inline constexpr const char* kTlsKeyFile = "agent-key.pem";
inline constexpr int kTlsCertValidityDays = 5 * 365;

// $STATE_DIRECTORY (systemd StateDirectory=, first entry), else
// $XDG_STATE_HOME/activelight, else $HOME/.local/state/activelight.
std::string defaultTlsStateDir();

// Loads dir/agent-cert.pem and dir/agent-key.pem, or creates both (folder
// 0700, key 0600) when neither exists. Refuses a key readable by group or
// others, a certificate whose key does not match, and a half-present pair.
Expected<TlsIdentity> loadOrCreateTlsIdentity(const std::string& dir, const std::string& commonName);

// "AB:CD:..." upper-case hex of SHA-256(der), as `openssl x509 -fingerprint -sha256` prints it.
std::string sha256Fingerprint(const std::string& der);

}  // namespace activelight::agent
