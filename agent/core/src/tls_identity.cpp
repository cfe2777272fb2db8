// Generating, storing and loading the agent's self-signed TLS certificate.
#include "activelight/agent/tls_identity.h"

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

namespace activelight::agent {
namespace {

namespace fs = std::filesystem;

// PEM files are a few hundred bytes; anything far larger is not ours.
constexpr std::size_t kMaxPemBytes = 64 * 1024;

struct Free {
    void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
    void operator()(X509* p) const { X509_free(p); }
    void operator()(BIO* p) const { BIO_free(p); }
    void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
    void operator()(BIGNUM* p) const { BN_free(p); }
};
template <typename T>
using Owned = std::unique_ptr<T, Free>;

std::string bioText(BIO* bio)
{
    char* data = nullptr;
    const long n = BIO_get_mem_data(bio, &data);
    return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

Expected<std::string> readBounded(const std::string& path)
{
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) {
        return Status::error("cannot read " + path);
    }
    std::string text(kMaxPemBytes + 1, '\0');
    const std::size_t n = std::fread(text.data(), 1, text.size(), f);
    std::fclose(f);
    if (n > kMaxPemBytes) {
        return Status::error(path + " is larger than 64 KiB: not a PEM certificate or key");
    }
    text.resize(n);
    return text;
}

// Writes `text` to path via a fresh temporary file with `mode`, then renames
// it into place, so a crash never leaves a half-written key behind.
Status writePrivateFile(const std::string& path, const std::string& text, mode_t mode)
{
    const std::string tmp = path + ".tmp";
    ::unlink(tmp.c_str());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd < 0) {
        return Status::error("cannot create " + tmp);
    }
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n <= 0) {
            ::close(fd);
            ::unlink(tmp.c_str());
            return Status::error("cannot write " + tmp);
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fchmod(fd, mode) != 0 || ::fsync(fd) != 0 || ::close(fd) != 0 ||
        ::rename(tmp.c_str(), path.c_str()) != 0) {
        ::unlink(tmp.c_str());
        return Status::error("cannot store " + path);
    }
    return Status::ok();
}

bool addExtension(X509* cert, int nid, const char* value)
{
    X509V3_CTX ctx;
    X509V3_set_ctx_nodb(&ctx);
    X509V3_set_ctx(&ctx, cert, cert, nullptr, nullptr, 0);
    Owned<X509_EXTENSION> ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
    return ext && X509_add_ext(cert, ext.get(), -1) == 1;
}

Expected<Owned<X509>> makeCertificate(EVP_PKEY* key, const std::string& commonName)
{
    Owned<X509> cert(X509_new());
    if (!cert || X509_set_version(cert.get(), 2) != 1) {
        return Status::error("OpenSSL: cannot create a certificate");
    }
    // 127-bit random serial: unique without any state, positive as RFC 5280 asks.
    unsigned char serial[16];
    if (RAND_bytes(serial, sizeof serial) != 1) {
        return Status::error("OpenSSL: no random bytes for the certificate serial");
    }
    serial[0] &= 0x7f;
    Owned<BIGNUM> bn(BN_bin2bn(serial, sizeof serial, nullptr));
    if (!bn || BN_to_ASN1_INTEGER(bn.get(), X509_get_serialNumber(cert.get())) == nullptr) {
        return Status::error("OpenSSL: cannot set the certificate serial");
    }
    // Valid from an hour ago (clock skew between rover and console) for five years.
    X509_gmtime_adj(X509_getm_notBefore(cert.get()), -3600);
    X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(kTlsCertValidityDays) * 86400);
    X509_NAME* name = X509_get_subject_name(cert.get());
    const std::string cn = commonName.substr(0, 64);
    X509_NAME_add_entry_by_txt(name, "O", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>("ActiveLight"), -1, -1, 0);
    X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
    X509_set_issuer_name(cert.get(), name);
    X509_set_pubkey(cert.get(), key);
    if (!addExtension(cert.get(), NID_basic_constraints, "critical,CA:FALSE") ||
        !addExtension(cert.get(), NID_key_usage, "critical,digitalSignature") ||
        !addExtension(cert.get(), NID_ext_key_usage, "serverAuth") ||
        !addExtension(cert.get(), NID_subject_key_identifier, "hash")) {
        return Status::error("OpenSSL: cannot add the certificate extensions");
    }
    if (X509_sign(cert.get(), key, EVP_sha256()) <= 0) {
        return Status::error("OpenSSL: cannot sign the certificate");
    }
    return cert;
}

Status generate(const std::string& certPath, const std::string& keyPath, const std::string& commonName)
{
    // ECDSA P-256: small, fast, and accepted by every TLS 1.2/1.3 stack Qt can load.
    Owned<EVP_PKEY> key(EVP_EC_gen("P-256"));
    if (!key) {
        return Status::error("OpenSSL: cannot generate an EC P-256 key");
    }
    auto cert = makeCertificate(key.get(), commonName);
    if (!cert) {
        return cert.status();
    }
    Owned<BIO> keyBio(BIO_new(BIO_s_mem()));
    Owned<BIO> certBio(BIO_new(BIO_s_mem()));
    if (!keyBio || !certBio ||
        PEM_write_bio_PrivateKey(keyBio.get(), key.get(), nullptr, nullptr, 0, nullptr, nullptr) != 1 ||
        PEM_write_bio_X509(certBio.get(), cert->get()) != 1) {
        return Status::error("OpenSSL: cannot encode the certificate and key");
    }
    if (Status s = writePrivateFile(keyPath, bioText(keyBio.get()), 0600); !s) {
        return s;
    }
    return writePrivateFile(certPath, bioText(certBio.get()), 0644);
}

std::string asn1TimeText(const ASN1_TIME* t)
{
    Owned<BIO> bio(BIO_new(BIO_s_mem()));
    if (!bio || ASN1_TIME_print(bio.get(), t) != 1) {
        return "?";
    }
    return bioText(bio.get());
}

Expected<TlsIdentity> load(const std::string& certPath, const std::string& keyPath)
{
    struct stat st {};
    if (::stat(keyPath.c_str(), &st) != 0) {
        return Status::error("cannot stat " + keyPath);
    }
    if ((st.st_mode & 077) != 0) {
        char mode[8];
        std::snprintf(mode, sizeof mode, "%03o", static_cast<unsigned>(st.st_mode & 0777));
        return Status::error(keyPath + " is readable by other users (mode " + mode +
                             "); run: chmod 600 " + keyPath);
    }
    auto certText = readBounded(certPath);
    auto keyText = readBounded(keyPath);
    if (!certText || !keyText) {
        return Status::error(!certText ? certText.error() : keyText.error());
    }
    Owned<BIO> certBio(BIO_new_mem_buf(certText->data(), static_cast<int>(certText->size())));
    Owned<BIO> keyBio(BIO_new_mem_buf(keyText->data(), static_cast<int>(keyText->size())));
    Owned<X509> cert(PEM_read_bio_X509(certBio.get(), nullptr, nullptr, nullptr));
    if (!cert) {
        return Status::error(certPath + " is not a PEM certificate");
    }
    Owned<EVP_PKEY> key(PEM_read_bio_PrivateKey(keyBio.get(), nullptr, nullptr, nullptr));
    if (!key) {
        return Status::error(keyPath + " is not an unencrypted PEM private key");
    }
    if (EVP_PKEY_get_base_id(key.get()) != EVP_PKEY_EC) {
        return Status::error(keyPath + " is not an EC key (the agent uses ECDSA P-256)");
    }
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
        return Status::error(keyPath + " does not belong to the certificate " + certPath);
    }
    TlsIdentity id;
    unsigned char* der = nullptr;
    const int derLen = i2d_X509(cert.get(), &der);
    if (derLen <= 0) {
        return Status::error("OpenSSL: cannot encode " + certPath);
    }
    id.certificateDer.assign(reinterpret_cast<const char*>(der), static_cast<std::size_t>(derLen));
    OPENSSL_free(der);
    id.certificatePem = *certText;
    id.privateKeyPem = *keyText;
    id.fingerprint = sha256Fingerprint(id.certificateDer);
    id.certPath = certPath;
    id.keyPath = keyPath;
    id.notAfter = asn1TimeText(X509_get0_notAfter(cert.get()));
    return id;
}

}  // namespace

std::string defaultTlsStateDir()
{
    const char* state = std::getenv("STATE_DIRECTORY");
    if (state != nullptr && *state != '\0') {
        const std::string all(state);
        return all.substr(0, all.find(':'));  // systemd lists several folders with ':'
    }
    const char* xdg = std::getenv("XDG_STATE_HOME");
    if (xdg != nullptr && *xdg == '/') {
        return std::string(xdg) + "/activelight";
    }
    const char* home = std::getenv("HOME");
    return std::string(home != nullptr && *home != '\0' ? home : ".") + "/.local/state/activelight";
}

std::string sha256Fingerprint(const std::string& der)
{
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (EVP_Digest(der.data(), der.size(), digest, &len, EVP_sha256(), nullptr) != 1) {
        return {};
    }
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned int i = 0; i < len; ++i) {
        if (i > 0) {
            out.push_back(':');
        }
        out.push_back(hex[digest[i] >> 4]);
        out.push_back(hex[digest[i] & 15]);
    }
    return out;
}

Expected<TlsIdentity> loadOrCreateTlsIdentity(const std::string& dir, const std::string& commonName)
{
    if (dir.empty()) {
        return Status::error("server.tls.cert_dir is empty");
    }
    std::error_code ec;
    if (!fs::exists(dir, ec)) {
        fs::create_directories(dir, ec);
        if (ec) {
            return Status::error("server.tls.cert_dir: cannot create '" + dir + "': " + ec.message());
        }
        ::chmod(dir.c_str(), 0700);
    } else if (!fs::is_directory(dir, ec)) {
        return Status::error("server.tls.cert_dir: '" + dir + "' is not a folder");
    }
    const std::string certPath = dir + "/" + kTlsCertFile;
    const std::string keyPath = dir + "/" + kTlsKeyFile;
    const bool haveCert = fs::exists(certPath, ec);
    const bool haveKey = fs::exists(keyPath, ec);
    if (haveCert != haveKey) {
        return Status::error("server.tls.cert_dir '" + dir + "' holds " +
                             (haveCert ? std::string(kTlsCertFile) + " but no " + kTlsKeyFile
                                       : std::string(kTlsKeyFile) + " but no " + kTlsCertFile) +
                             "; restore the missing file or remove both to generate a new certificate");
    }
    bool generated = false;
    if (!haveCert) {
        if (Status s = generate(certPath, keyPath, commonName); !s) {
            return Status::error("server.tls.cert_dir '" + dir + "': " + s.message());
        }
        generated = true;
    }
    auto id = load(certPath, keyPath);
    if (!id) {
        return Status::error("server.tls.cert_dir '" + dir + "': " + id.error());
    }
    id->generated = generated;
    return id;
}

}  // namespace activelight::agent
