// Tests of the agent's TLS identity: generation, file modes, reuse, refusal
// of unsafe or inconsistent files, and the fingerprint format (checked
// against the openssl command-line tool).
#include "activelight/agent/tls_identity.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace activelight::agent {
namespace {

namespace fs = std::filesystem;

class TlsIdentityTest : public ::testing::Test {
protected:
    TlsIdentityTest()
    {
        char pattern[] = "/tmp/activelight-tls-test-XXXXXX";
        root_ = ::mkdtemp(pattern);
        dir_ = root_ + "/state/activelight";
    }
    ~TlsIdentityTest() override { fs::remove_all(root_); }

    static unsigned mode(const std::string& path)
    {
        struct stat st {};
        ::stat(path.c_str(), &st);
        return st.st_mode & 0777;
    }

    std::string root_;
    std::string dir_;
};

TEST_F(TlsIdentityTest, FirstStartGeneratesAPrivateKeyAndCertificate)
{
    auto id = loadOrCreateTlsIdentity(dir_, "activelight-agent merlin");
    ASSERT_TRUE(id) << id.error();
    EXPECT_TRUE(id->generated);
    EXPECT_EQ(mode(id->keyPath), 0600U);
    EXPECT_EQ(mode(dir_), 0700U);
    EXPECT_EQ(id->certPath, dir_ + "/agent-cert.pem");
    EXPECT_NE(id->certificatePem.find("BEGIN CERTIFICATE"), std::string::npos);
    EXPECT_NE(id->privateKeyPem.find("PRIVATE KEY"), std::string::npos);
    EXPECT_EQ(id->fingerprint.size(), 95U);
    EXPECT_EQ(id->fingerprint, sha256Fingerprint(id->certificateDer));
}

TEST_F(TlsIdentityTest, LaterStartsReuseTheSameCertificate)
{
    auto first = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(first) << first.error();
    auto second = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(second) << second.error();
    EXPECT_FALSE(second->generated);
    EXPECT_EQ(second->fingerprint, first->fingerprint);
    // Removing both files rotates the certificate.
    fs::remove(first->certPath);
    fs::remove(first->keyPath);
    auto third = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(third) << third.error();
    EXPECT_TRUE(third->generated);
    EXPECT_NE(third->fingerprint, first->fingerprint);
}

TEST_F(TlsIdentityTest, FingerprintMatchesTheOpensslTool)
{
    auto id = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(id) << id.error();
    const std::string cmd = "openssl x509 -noout -fingerprint -sha256 -in " + id->certPath;
    std::FILE* p = ::popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::array<char, 256> line{};
    ASSERT_NE(std::fgets(line.data(), line.size(), p), nullptr);
    ::pclose(p);
    std::string text(line.data());
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) {
        text.pop_back();
    }
    // "sha256 Fingerprint=AB:CD:..." (the prefix's case differs between versions).
    ASSERT_NE(text.find('='), std::string::npos) << text;
    EXPECT_EQ(text.substr(text.find('=') + 1), id->fingerprint);
    // And it is a TLS server certificate, self-signed, ECDSA.
    const std::string text2 = "openssl x509 -noout -text -in " + id->certPath;
    p = ::popen(text2.c_str(), "r");
    std::string all;
    while (std::fgets(line.data(), line.size(), p) != nullptr) {
        all += line.data();
    }
    ::pclose(p);
    EXPECT_NE(all.find("prime256v1"), std::string::npos) << all;
    EXPECT_NE(all.find("TLS Web Server Authentication"), std::string::npos) << all;
    EXPECT_NE(all.find("CA:FALSE"), std::string::npos) << all;
}

TEST_F(TlsIdentityTest, KeyReadableByOthersIsRefused)
{
    auto id = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(id) << id.error();
    ::chmod(id->keyPath.c_str(), 0644);
    auto again = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_FALSE(again);
    EXPECT_NE(again.error().find("chmod 600"), std::string::npos) << again.error();
    EXPECT_NE(again.error().find("server.tls.cert_dir"), std::string::npos) << again.error();
}

TEST_F(TlsIdentityTest, HalfAPairIsRefusedNotSilentlyReplaced)
{
    auto id = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_TRUE(id) << id.error();
    fs::remove(id->keyPath);
    auto again = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_FALSE(again);
    EXPECT_NE(again.error().find("but no agent-key.pem"), std::string::npos) << again.error();
    EXPECT_TRUE(fs::exists(id->certPath));
}

TEST_F(TlsIdentityTest, KeyOfAnotherCertificateIsRefused)
{
    auto a = loadOrCreateTlsIdentity(dir_ + "/a", "a");
    auto b = loadOrCreateTlsIdentity(dir_ + "/b", "b");
    ASSERT_TRUE(a && b);
    fs::copy_file(b->keyPath, a->keyPath, fs::copy_options::overwrite_existing);
    ::chmod(a->keyPath.c_str(), 0600);
    auto mixed = loadOrCreateTlsIdentity(dir_ + "/a", "a");
    ASSERT_FALSE(mixed);
    EXPECT_NE(mixed.error().find("does not belong"), std::string::npos) << mixed.error();
}

TEST_F(TlsIdentityTest, GarbageFilesAreErrorsNamingTheFile)
{
    fs::create_directories(dir_);
    std::ofstream(dir_ + "/agent-cert.pem") << "not a certificate\n";
    std::ofstream(dir_ + "/agent-key.pem") << "not a key\n";
    ::chmod((dir_ + "/agent-key.pem").c_str(), 0600);
    auto id = loadOrCreateTlsIdentity(dir_, "a");
    ASSERT_FALSE(id);
    EXPECT_NE(id.error().find("agent-cert.pem is not a PEM certificate"), std::string::npos) << id.error();
}

TEST_F(TlsIdentityTest, CertDirThatIsAFileIsAnError)
{
    std::ofstream(root_ + "/file") << "x";
    auto id = loadOrCreateTlsIdentity(root_ + "/file", "a");
    ASSERT_FALSE(id);
    EXPECT_NE(id.error().find("is not a folder"), std::string::npos) << id.error();
}

TEST(TlsStateDir, FollowsSystemdThenXdgThenHome)
{
    const char* oldHome = std::getenv("HOME");
    const std::string home = oldHome != nullptr ? oldHome : "";
    ::setenv("STATE_DIRECTORY", "/var/lib/activelight:/var/lib/other", 1);
    EXPECT_EQ(defaultTlsStateDir(), "/var/lib/activelight");
    ::unsetenv("STATE_DIRECTORY");
    ::setenv("XDG_STATE_HOME", "/home/op/.state", 1);
    EXPECT_EQ(defaultTlsStateDir(), "/home/op/.state/activelight");
    ::unsetenv("XDG_STATE_HOME");
    ::setenv("HOME", "/home/op", 1);
    EXPECT_EQ(defaultTlsStateDir(), "/home/op/.local/state/activelight");
    ::setenv("HOME", home.c_str(), 1);
}

}  // namespace
}  // namespace activelight::agent
