// Screenshot of the real console connected to the real activelight-agent
// running a sim:// scene, rendered under Xvfb. The PNG lands in the build
// directory; with ACTIVELIGHT_UPDATE_DOC_IMAGES=1 also in docs/images/.
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QImage>
#include <QProcess>
#include <QRegularExpression>
#include <QStandardPaths>
#include <QTemporaryDir>

#include <gtest/gtest.h>

#include <utility>
#include <vector>

namespace {

// Reads the agent's stderr until it reports its port; 0 on failure.
quint16 waitForPort(QProcess& agent, QString& log)
{
    const QRegularExpression re(QStringLiteral("listening on port (\\d+)"));
    for (int i = 0; i < 600 && agent.state() != QProcess::NotRunning; ++i) {
        agent.waitForReadyRead(100);
        log += QString::fromLocal8Bit(agent.readAllStandardError());
        const auto m = re.match(log);
        if (m.hasMatch()) {
            return static_cast<quint16>(m.captured(1).toUInt());
        }
    }
    return 0;
}

// Bad screenshot options are refused before any window opens, naming the
// option and its range.
TEST(ConsoleScreenshot, BadScreenshotOptionsNameTheOptionAndRange)
{
    const QString consoleBin = QStringLiteral(ACTIVELIGHT_CONSOLE_BIN);
    const std::vector<std::pair<QStringList, QString>> cases{
        {{QStringLiteral("--screenshot-after"), QStringLiteral("0")}, QStringLiteral("--screenshot-after: '0' is not a number of seconds in [0.1, 3600]")},
        {{QStringLiteral("--screenshot-frames"), QStringLiteral("-1")}, QStringLiteral("--screenshot-frames: '-1' is not a whole number in [0, 100000]")},
        {{QStringLiteral("--screenshot-frames"), QStringLiteral("ten")}, QStringLiteral("--screenshot-frames: 'ten' is not a whole number in [0, 100000]")},
    };
    for (const auto& [args, message] : cases) {
        QProcess console;
        console.start(consoleBin, QStringList{QStringLiteral("--screenshot"), QStringLiteral("unused.png")} + args);
        ASSERT_TRUE(console.waitForFinished(30000));
        EXPECT_NE(console.exitCode(), 0) << args.join(' ').toStdString();
        const QString err = QString::fromLocal8Bit(console.readAllStandardError());
        EXPECT_TRUE(err.contains(message)) << err.toStdString();
    }
}

TEST(ConsoleScreenshot, RealConsoleOnRealAgentWithSimScene)
{
    // The build tree's agent, or another one (e.g. a separate build) named by the environment.
    const QString agentBin = qEnvironmentVariableIsSet("ACTIVELIGHT_AGENT_BIN")
                                 ? qEnvironmentVariable("ACTIVELIGHT_AGENT_BIN")
                                 : QStringLiteral(ACTIVELIGHT_AGENT_BIN);
    const QString consoleBin = QStringLiteral(ACTIVELIGHT_CONSOLE_BIN);
    if (!QFileInfo(agentBin).isExecutable()) {
        GTEST_SKIP() << "activelight-agent is not built (" << agentBin.toStdString() << ")";
    }
    const QString xvfb = QStandardPaths::findExecutable(QStringLiteral("xvfb-run"));
    if (xvfb.isEmpty()) {
        GTEST_SKIP() << "xvfb-run is not installed";
    }
    QTemporaryDir tmp;
    ASSERT_TRUE(tmp.isValid());

    QProcess agent;
    agent.setProgram(agentBin);
    agent.setArguments({QStringLiteral("--source"), QStringLiteral("sim://demo"), QStringLiteral("--listen"),
                        QStringLiteral("127.0.0.1:0"), QStringLiteral("--serial"), QStringLiteral("none"),
                        QStringLiteral("--record-dir"), tmp.filePath(QStringLiteral("clips")),
                        QStringLiteral("--tls-cert-dir"), tmp.filePath(QStringLiteral("state"))});
    agent.start();
    ASSERT_TRUE(agent.waitForStarted(10000));
    QString agentLog;
    const quint16 port = waitForPort(agent, agentLog);
    ASSERT_NE(port, 0) << "agent did not report its port:\n" << agentLog.toStdString();
    // The product path: TLS, the console pre-pinned to the fingerprint the agent logged.
    const QRegularExpressionMatch fp =
        QRegularExpression(QStringLiteral("SHA-256 fingerprint ([0-9A-F:]{95})")).match(agentLog);
    ASSERT_TRUE(fp.hasMatch()) << agentLog.toStdString();

    const QString out = QStringLiteral(ACTIVELIGHT_SCREENSHOT_OUT);
    QFile::remove(out);
    QProcess console;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.remove(QStringLiteral("QT_QPA_PLATFORM"));  // the real xcb platform, on Xvfb
    console.setProcessEnvironment(env);
    console.setProgram(xvfb);
    console.setArguments({QStringLiteral("-a"), QStringLiteral("-s"), QStringLiteral("-screen 0 1600x1000x24"), consoleBin,
                          QStringLiteral("--settings"), tmp.filePath(QStringLiteral("console.ini")),
                          QStringLiteral("--host"), QStringLiteral("127.0.0.1"), QStringLiteral("--port"),
                          QString::number(port), QStringLiteral("--agent-fingerprint"), fp.captured(1),
                          QStringLiteral("--take-control"), QStringLiteral("--screenshot"), out,
                          QStringLiteral("--screenshot-after"), QStringLiteral("8"),
                          // Waits on for frames where a sanitizer slows the agent's start.
                          QStringLiteral("--screenshot-frames"), QStringLiteral("10")});
    console.start();
    ASSERT_TRUE(console.waitForStarted(10000));
    // --screenshot-after 8 plus at most 60 s waiting for frames.
    const bool finished = console.waitForFinished(90000);
    const QString consoleOut = QString::fromLocal8Bit(console.readAllStandardOutput());
    const QString consoleErr = QString::fromLocal8Bit(console.readAllStandardError());
    agent.terminate();
    agent.waitForFinished(10000);
    ASSERT_TRUE(finished) << consoleErr.toStdString();
    EXPECT_EQ(console.exitCode(), 0) << consoleOut.toStdString() << consoleErr.toStdString();
    std::printf("%s", qPrintable(consoleOut));

    const QImage shot(out);
    ASSERT_FALSE(shot.isNull()) << "no screenshot at " << out.toStdString();
    EXPECT_GE(shot.width(), 1000);
    // The console saw the agent's frames (shown > 0) while connected.
    const auto m = QRegularExpression(QStringLiteral("\\((\\d+) frames shown")).match(consoleOut);
    ASSERT_TRUE(m.hasMatch()) << consoleOut.toStdString();
    EXPECT_GT(m.captured(1).toInt(), 0) << consoleOut.toStdString() << agentLog.toStdString();
    EXPECT_TRUE(consoleOut.contains(QStringLiteral("Connected"))) << consoleOut.toStdString();

    if (qEnvironmentVariable("ACTIVELIGHT_UPDATE_DOC_IMAGES") == QLatin1String("1")) {
        const QString doc = QStringLiteral(ACTIVELIGHT_DOC_IMAGE);
        QDir().mkpath(QFileInfo(doc).path());
        QFile::remove(doc);
        EXPECT_TRUE(QFile::copy(out, doc));
    }
}

}  // namespace
