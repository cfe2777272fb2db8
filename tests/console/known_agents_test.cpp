// KnownAgents: pins per host:port in settings and in memory, forgetting,
// fingerprint and endpoint parsing.
#include "activelight/console/known_agents.h"

#include <QSettings>
#include <QTemporaryDir>

#include <gtest/gtest.h>

namespace activelight::console {
namespace {

const QString kFp = QStringLiteral(
    "AA:BB:CC:DD:EE:FF:00:11:22:33:44:55:66:77:88:99:AA:BB:CC:DD:EE:FF:00:11:22:33:44:55:66:77:88:99");

TEST(KnownAgents, PinsArePerHostAndPortAndSurviveARestart)
{
    QTemporaryDir dir;
    const QString file = dir.filePath(QStringLiteral("console.ini"));
    {
        QSettings settings(file, QSettings::IniFormat);
        KnownAgents known(&settings);
        EXPECT_TRUE(known.fingerprint(QStringLiteral("rover.local"), 7400).isEmpty());
        known.pin(QStringLiteral("Rover.Local"), 7400, kFp);
        EXPECT_EQ(known.fingerprint(QStringLiteral("rover.local"), 7400), kFp);  // host names ignore case
        EXPECT_TRUE(known.fingerprint(QStringLiteral("rover.local"), 7401).isEmpty());
        EXPECT_TRUE(known.fingerprint(QStringLiteral("10.0.0.2"), 7400).isEmpty());
        known.pin(QStringLiteral("::1"), 7400, QStringLiteral("X"));
    }
    QSettings settings(file, QSettings::IniFormat);
    KnownAgents known(&settings);
    EXPECT_EQ(known.fingerprint(QStringLiteral("rover.local"), 7400), kFp);
    EXPECT_EQ(known.fingerprint(QStringLiteral("::1"), 7400), QStringLiteral("X"));
    const auto all = known.all();
    ASSERT_EQ(all.size(), 2);
    EXPECT_EQ(all[0].first, QStringLiteral("[::1]:7400"));
    EXPECT_EQ(all[1].first, QStringLiteral("rover.local:7400"));
}

TEST(KnownAgents, ForgetRemovesOnlyThatAgent)
{
    QTemporaryDir dir;
    QSettings settings(dir.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
    KnownAgents known(&settings);
    known.pin(QStringLiteral("a"), 1, kFp);
    known.pin(QStringLiteral("b"), 1, kFp);
    EXPECT_TRUE(known.forget(QStringLiteral("a"), 1));
    EXPECT_FALSE(known.forget(QStringLiteral("a"), 1));
    EXPECT_TRUE(known.fingerprint(QStringLiteral("a"), 1).isEmpty());
    EXPECT_EQ(known.fingerprint(QStringLiteral("b"), 1), kFp);
}

TEST(KnownAgents, InMemoryStoreWithoutSettings)
{
    KnownAgents known;
    known.pin(QStringLiteral("127.0.0.1"), 7400, kFp);
    EXPECT_EQ(known.fingerprint(QStringLiteral("127.0.0.1"), 7400), kFp);
    EXPECT_EQ(known.all().size(), 1);
    EXPECT_TRUE(known.forget(QStringLiteral("127.0.0.1"), 7400));
    EXPECT_TRUE(known.all().isEmpty());
}

TEST(KnownAgents, FingerprintParsingAcceptsTheCommonSpellings)
{
    const QString bare = QString(kFp).remove(QLatin1Char(':'));
    EXPECT_EQ(parseFingerprint(kFp).value(), kFp);
    EXPECT_EQ(parseFingerprint(bare.toLower()).value(), kFp);
    EXPECT_EQ(parseFingerprint(QStringLiteral("sha256 Fingerprint=") + kFp).value(), kFp);
    EXPECT_EQ(parseFingerprint(QStringLiteral("SHA256:") + kFp).value(), kFp);
    EXPECT_EQ(parseFingerprint(QStringLiteral("  ") + kFp + QStringLiteral("\n")).value(), kFp);
    auto shortOne = parseFingerprint(QStringLiteral("AA:BB"));
    ASSERT_FALSE(shortOne);
    EXPECT_NE(shortOne.error().find("64 hex digits"), std::string::npos);
    EXPECT_FALSE(parseFingerprint(bare.left(63) + QStringLiteral("G")));
    EXPECT_FALSE(parseFingerprint(QString()));
}

TEST(KnownAgents, FormatsLikeTheOpensslTool)
{
    EXPECT_EQ(formatFingerprint(QByteArray::fromHex("00ff10")), QStringLiteral("00:FF:10"));
    EXPECT_EQ(certificateFingerprint(QByteArray("x")).size(), 95);
}

TEST(KnownAgents, EndpointParsing)
{
    auto a = parseEndpoint(QStringLiteral("rover.local:7400"));
    ASSERT_TRUE(a);
    EXPECT_EQ(a->first, QStringLiteral("rover.local"));
    EXPECT_EQ(a->second, 7400);
    auto b = parseEndpoint(QStringLiteral("[::1]:7400"));
    ASSERT_TRUE(b);
    EXPECT_EQ(b->first, QStringLiteral("::1"));
    EXPECT_EQ(KnownAgents::endpoint(b->first, b->second), QStringLiteral("[::1]:7400"));
    EXPECT_FALSE(parseEndpoint(QStringLiteral("rover.local")));
    EXPECT_FALSE(parseEndpoint(QStringLiteral("rover.local:0")));
    EXPECT_FALSE(parseEndpoint(QStringLiteral("rover.local:70000")));
    auto bad = parseEndpoint(QStringLiteral("::1:7400"));
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().find("HOST:PORT"), std::string::npos);
}

}  // namespace
}  // namespace activelight::console
