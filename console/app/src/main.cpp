// activelight-console: the operator console's entry point (options, window).
#include "activelight/console/connection_dialog.h"
#include "activelight/console/known_agents.h"
#include "activelight/console/main_window.h"

#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QPalette>
#include <QSettings>
#include <QStyleFactory>
#include <QTimer>

#include <cstdio>
#include <memory>

namespace {

using activelight::console::ConnectionSettings;

void applyDarkPalette(QApplication& app)
{
    // A dark theme keeps the camera images and the red warnings the brightest things on screen.
    app.setStyle(QStyleFactory::create(QStringLiteral("Fusion")));
    QPalette p;
    p.setColor(QPalette::Window, QColor(40, 42, 48));
    p.setColor(QPalette::WindowText, QColor(230, 230, 235));
    p.setColor(QPalette::Base, QColor(28, 30, 35));
    p.setColor(QPalette::AlternateBase, QColor(44, 46, 52));
    p.setColor(QPalette::Text, QColor(230, 230, 235));
    p.setColor(QPalette::Button, QColor(55, 58, 66));
    p.setColor(QPalette::ButtonText, QColor(235, 235, 240));
    p.setColor(QPalette::Highlight, QColor(60, 130, 220));
    p.setColor(QPalette::HighlightedText, Qt::white);
    p.setColor(QPalette::ToolTipBase, QColor(28, 30, 35));
    p.setColor(QPalette::ToolTipText, QColor(230, 230, 235));
    p.setColor(QPalette::Disabled, QPalette::Text, QColor(120, 120, 128));
    p.setColor(QPalette::Disabled, QPalette::ButtonText, QColor(120, 120, 128));
    p.setColor(QPalette::Disabled, QPalette::WindowText, QColor(120, 120, 128));
    app.setPalette(p);
}

int fail(const QString& message)
{
    std::fprintf(stderr, "activelight-console: %s\n", qPrintable(message));
    return 2;
}

}  // namespace

int main(int argc, char** argv)
{
    QCoreApplication::setOrganizationName(QStringLiteral("ActiveLight"));
    QCoreApplication::setApplicationName(QStringLiteral("activelight-console"));
    QCoreApplication::setApplicationVersion(QStringLiteral(ACTIVELIGHT_CONSOLE_VERSION));

    QCommandLineParser parser;
    parser.setApplicationDescription(
        QStringLiteral("Operator console for activelight-agent: live and background-subtracted views,\n"
                       "obstacle warnings, teleoperation, live tuning, telemetry and recording."));
    const QCommandLineOption help = parser.addHelpOption();
    const QCommandLineOption version = parser.addVersionOption();
    const QCommandLineOption host({QStringLiteral("host")}, QStringLiteral("Agent host name or address (default: last used, else 127.0.0.1)."), QStringLiteral("H"));
    const QCommandLineOption port({QStringLiteral("port")}, QStringLiteral("Agent TCP port, 1-65535 (default: last used, else 7400)."), QStringLiteral("P"));
    const QCommandLineOption op({QStringLiteral("operator")}, QStringLiteral("Operator name sent with the authentication."), QStringLiteral("NAME"));
    const QCommandLineOption keyFile({QStringLiteral("key-file")}, QStringLiteral("File holding the operator key as hex digits, as in the agent's server.operators[].key (whitespace ignored)."), QStringLiteral("F"));
    const QCommandLineOption connectNow({QStringLiteral("connect")}, QStringLiteral("Connect at once instead of showing the connect dialog."));
    const QCommandLineOption takeControl({QStringLiteral("take-control")}, QStringLiteral("Ask for control as soon as connected (otherwise the console starts watching)."));
    const QCommandLineOption showTab({QStringLiteral("show-tab")}, QStringLiteral("Tab shown at start: telemetry, tuning or recording."), QStringLiteral("NAME"), QStringLiteral("telemetry"));
    const QCommandLineOption screenshot({QStringLiteral("screenshot")}, QStringLiteral("Save a PNG of the window to OUT.png and exit (see --screenshot-after)."), QStringLiteral("OUT.png"));
    const QCommandLineOption after({QStringLiteral("screenshot-after")}, QStringLiteral("Seconds to run before the screenshot, 0.1-3600 (default 5)."), QStringLiteral("SECONDS"), QStringLiteral("5"));
    const QCommandLineOption afterFrames({QStringLiteral("screenshot-frames")}, QStringLiteral("After --screenshot-after, wait until this many frames have been shown, 0-100000 (default 0), at most 60 s more; the screenshot is taken either way."), QStringLiteral("N"), QStringLiteral("0"));
    const QCommandLineOption fingerprint({QStringLiteral("agent-fingerprint")}, QStringLiteral("Expected SHA-256 fingerprint of the agent's TLS certificate (as activelight-agent --print-fingerprint prints it); pins it for HOST:PORT, replacing an old pin."), QStringLiteral("FP"));
    const QCommandLineOption acceptNew({QStringLiteral("accept-new-agent")}, QStringLiteral("Pin the certificate of an agent seen for the first time without asking (scripts; the fingerprint is printed on stderr). Without it the console shows the fingerprint and asks the operator; with --agent-fingerprint nothing is asked either."));
    const QCommandLineOption plaintext({QStringLiteral("insecure-plaintext")}, QStringLiteral("Connect without TLS, to an agent started with --insecure-plaintext on this machine (development only)."));
    const QCommandLineOption forget({QStringLiteral("forget-agent")}, QStringLiteral("Remove the pinned certificate of HOST:PORT (after the agent's certificate was replaced on purpose) and exit."), QStringLiteral("HOST:PORT"));
    const QCommandLineOption listKnown({QStringLiteral("known-agents")}, QStringLiteral("List the pinned agent certificates and exit."));
    const QCommandLineOption settingsFile({QStringLiteral("settings")}, QStringLiteral("Keep settings (recent agents, overlays, tuning) in this INI file instead of the user's."), QStringLiteral("FILE"));
    parser.addOptions({host, port, op, keyFile, connectNow, takeControl, showTab, screenshot, after, afterFrames, fingerprint,
                       acceptNew, plaintext, forget, listKnown, settingsFile});
    // Parsed before the QApplication exists so --help works without a display.
    QStringList args;
    for (int i = 0; i < argc; ++i) {
        args << QString::fromLocal8Bit(argv[i]);
    }
    if (!parser.parse(args)) {
        return fail(parser.errorText() + QStringLiteral(" (see --help)"));
    }
    if (parser.isSet(help)) {
        std::fputs(qPrintable(parser.helpText().replace(QStringLiteral("<executable_name>"), QStringLiteral("activelight-console"))), stdout);
        return 0;
    }
    if (parser.isSet(version)) {
        std::printf("activelight-console %s\n", ACTIVELIGHT_CONSOLE_VERSION);
        return 0;
    }
    if (!parser.positionalArguments().isEmpty()) {
        return fail(QStringLiteral("unexpected argument '%1' (see --help)").arg(parser.positionalArguments().front()));
    }

    std::unique_ptr<QSettings> settings = parser.isSet(settingsFile)
                                              ? std::make_unique<QSettings>(parser.value(settingsFile), QSettings::IniFormat)
                                              : std::make_unique<QSettings>();
    activelight::console::KnownAgents known(settings.get());
    if (parser.isSet(listKnown)) {
        for (const auto& [endpoint, fp] : known.all()) {
            std::printf("%s %s\n", qPrintable(endpoint), qPrintable(fp));
        }
        return 0;
    }
    if (parser.isSet(forget)) {
        auto endpoint = activelight::console::parseEndpoint(parser.value(forget));
        if (!endpoint) {
            return fail(QStringLiteral("--forget-agent: %1").arg(QString::fromStdString(endpoint.error())));
        }
        const QString name = activelight::console::KnownAgents::endpoint(endpoint->first, endpoint->second);
        if (!known.forget(endpoint->first, endpoint->second)) {
            std::printf("no certificate pinned for %s\n", qPrintable(name));
            return 0;
        }
        std::printf("forgot the pinned certificate of %s; the next connection pins the agent's current one\n",
                    qPrintable(name));
        return 0;
    }
    const QList<activelight::console::RecentAgent> recent = activelight::console::loadRecentAgents(*settings);
    ConnectionSettings target;
    if (!recent.isEmpty()) {
        target.host = recent.front().host;
        target.port = recent.front().port;
        target.operatorName = recent.front().operatorName;
    }
    if (target.operatorName.isEmpty()) {
        target.operatorName = qEnvironmentVariable("USER", QStringLiteral("operator"));
    }
    if (parser.isSet(host)) {
        target.host = parser.value(host);
    }
    if (parser.isSet(port)) {
        bool ok = false;
        const uint p = parser.value(port).toUInt(&ok);
        if (!ok || p < 1 || p > 65535) {
            return fail(QStringLiteral("--port: '%1' is not a port number in [1, 65535]").arg(parser.value(port)));
        }
        target.port = static_cast<quint16>(p);
    }
    if (parser.isSet(op)) {
        target.operatorName = parser.value(op);
    }
    if (parser.isSet(keyFile)) {
        auto key = activelight::console::loadOperatorKey(parser.value(keyFile));
        if (!key) {
            return fail(QStringLiteral("--key-file: %1").arg(QString::fromStdString(key.error())));
        }
        target.key = *key;
    }
    if (parser.isSet(fingerprint)) {
        auto fp = activelight::console::parseFingerprint(parser.value(fingerprint));
        if (!fp) {
            return fail(QStringLiteral("--agent-fingerprint: %1").arg(QString::fromStdString(fp.error())));
        }
        target.expectedFingerprint = *fp;
    }
    target.insecurePlaintext = parser.isSet(plaintext);
    if (parser.isSet(acceptNew)) {
        target.firstUse = activelight::console::ConnectionSettings::FirstUse::Accept;
    }
    bool okAfter = false;
    const double afterSeconds = parser.value(after).toDouble(&okAfter);
    if (!okAfter || afterSeconds < 0.1 || afterSeconds > 3600) {
        return fail(QStringLiteral("--screenshot-after: '%1' is not a number of seconds in [0.1, 3600]").arg(parser.value(after)));
    }
    bool okFrames = false;
    const int minFrames = parser.value(afterFrames).toInt(&okFrames);
    if (!okFrames || minFrames < 0 || minFrames > 100000) {
        return fail(QStringLiteral("--screenshot-frames: '%1' is not a whole number in [0, 100000]").arg(parser.value(afterFrames)));
    }

    const QStringList tabs{QStringLiteral("telemetry"), QStringLiteral("tuning"), QStringLiteral("recording")};
    const int tab = static_cast<int>(tabs.indexOf(parser.value(showTab)));
    if (tab < 0) {
        return fail(QStringLiteral("--show-tab: '%1' is not one of telemetry, tuning, recording").arg(parser.value(showTab)));
    }

    QApplication app(argc, argv);
    applyDarkPalette(app);
    activelight::console::MainWindow window(settings.get());
    QObject::connect(window.connection(), &activelight::console::AgentConnection::agentCertificatePinned, &window,
                     [](const QString& endpoint, const QString& fp) {
                         std::fprintf(stderr, "activelight-console: pinned the certificate of %s, SHA-256 %s\n",
                                      qPrintable(endpoint), qPrintable(fp));
                     });
    window.setTakeControlOnConnect(parser.isSet(takeControl));
    window.showTab(tab);
    window.show();
    if (parser.isSet(connectNow) || parser.isSet(screenshot)) {
        window.connectToAgent(target);
    } else {
        QTimer::singleShot(0, &window, &activelight::console::MainWindow::showConnectDialog);
    }
    if (parser.isSet(screenshot)) {
        const QString out = parser.value(screenshot);
        // Polls every 100 ms from --screenshot-after on until enough frames
        // were shown or the extra wait has run out.
        constexpr qint64 kMaxFrameWaitMs = 60'000;
        auto* poll = new QTimer(&window);
        poll->setInterval(100);
        auto waited = std::make_shared<QElapsedTimer>();
        QObject::connect(poll, &QTimer::timeout, &window, [&window, out, poll, waited, minFrames]() {
            if (window.framesShown() < static_cast<std::uint64_t>(minFrames) && waited->elapsed() < kMaxFrameWaitMs) {
                return;
            }
            poll->stop();
            const bool saved = window.saveScreenshot(out);
            std::fprintf(saved ? stdout : stderr,
                         "%s %s (%llu frames shown, %llu dropped, capture-to-display median %.1f ms, %s)\n",
                         saved ? "screenshot saved to" : "cannot write screenshot", qPrintable(out),
                         static_cast<unsigned long long>(window.framesShown()),
                         static_cast<unsigned long long>(window.framesDropped()),
                         window.captureToDisplayMedianMs(),
                         qPrintable(activelight::console::connectionStateName(window.connection()->state())));
            QApplication::exit(saved ? 0 : 1);
        });
        QTimer::singleShot(static_cast<int>(afterSeconds * 1000), &window, [poll, waited] {
            waited->start();
            poll->start();
        });
    }
    return QApplication::exec();
}
