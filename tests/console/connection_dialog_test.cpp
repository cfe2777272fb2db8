// ConnectionDialog helpers: operator key parsing and the recent agents list.
#include "activelight/console/connection_dialog.h"

#include <QFile>
#include <QSettings>
#include <QTemporaryDir>

#include <gtest/gtest.h>

namespace activelight::console {
namespace {

TEST(ConnectionDialog, KeysAreHexLikeTheAgentConfig)
{
    auto key = parseOperatorKey("00112233445566778899aabbccddeeff\n");
    ASSERT_TRUE(key) << key.error();
    EXPECT_EQ(key->size(), 16);
    EXPECT_EQ(static_cast<unsigned char>(key->at(15)), 0xffu);
    EXPECT_FALSE(parseOperatorKey("not hex at all, certainly not"));
    EXPECT_FALSE(parseOperatorKey("0011"));  // too short
    EXPECT_FALSE(parseOperatorKey("00112233445566778899aabbccddeeff0"));  // odd
}

TEST(ConnectionDialog, KeyFileErrorsNameTheFile)
{
    QTemporaryDir dir;
    const QString missing = dir.filePath(QStringLiteral("missing.key"));
    auto a = loadOperatorKey(missing);
    ASSERT_FALSE(a);
    EXPECT_NE(a.error().find("missing.key"), std::string::npos);
    const QString big = dir.filePath(QStringLiteral("big.key"));
    QFile f(big);
    ASSERT_TRUE(f.open(QIODevice::WriteOnly));
    f.write(QByteArray(5000, 'a'));
    f.close();
    EXPECT_FALSE(loadOperatorKey(big));
}

TEST(ConnectionDialog, RecentAgentsAreMostRecentFirstWithoutDuplicates)
{
    QTemporaryDir dir;
    QSettings settings(dir.filePath(QStringLiteral("s.ini")), QSettings::IniFormat);
    rememberAgent(settings, {QStringLiteral("rover1"), 7450, QStringLiteral("ada"), {}});
    rememberAgent(settings, {QStringLiteral("rover2"), 7451, QStringLiteral("ada"), QStringLiteral("/k")});
    rememberAgent(settings, {QStringLiteral("rover1"), 7450, QStringLiteral("ada"), {}});
    const auto list = loadRecentAgents(settings);
    ASSERT_EQ(list.size(), 2);
    EXPECT_EQ(list[0].host, QStringLiteral("rover1"));
    EXPECT_EQ(list[1].keyFile, QStringLiteral("/k"));
    for (int i = 0; i < 15; ++i) {
        rememberAgent(settings, {QStringLiteral("h%1").arg(i), 1, {}, {}});
    }
    EXPECT_EQ(loadRecentAgents(settings).size(), 10);
}

}  // namespace
}  // namespace activelight::console
