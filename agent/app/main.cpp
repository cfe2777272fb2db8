// activelight-agent: the headless rover agent (see docs/agent.md).
#include "activelight/agent/agent.h"
#include "activelight/agent/config.h"
#include "activelight/agent/tls_identity.h"

#include <CLI/CLI.hpp>
#include <QCoreApplication>
#include <QSocketNotifier>
#include <QTimer>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <sys/signalfd.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

namespace {

// SIGTERM and SIGINT are blocked in every thread (before any is created) and
// read from a signalfd in the Qt thread: a clean shutdown without a polling
// timer waking the idle agent. Returns the descriptor, -1 on failure.
int blockTerminationSignals()
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) {
        return -1;
    }
    return signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
}

struct Overrides {
    std::string config;
    std::string source;
    std::string listen;
    std::string serial;
    int baud = 0;
    std::string detector;
    std::string recordDir;
    bool asFast = false;
    bool noLoop = false;
    std::string logLevel;
    bool headlessPrint = false;
    bool noAuth = false;
    bool insecurePlaintext = false;
    std::string tlsCertDir;
    bool printFingerprint = false;
    std::string logFormat = "text";
    double runFor = 0.0;
};

void applyOverrides(const Overrides& o, activelight::agent::AgentConfig& c, std::string& error)
{
    if (!o.source.empty()) c.camera.source = o.source;
    if (!o.listen.empty()) {
        if (auto s = activelight::agent::parseListen(o.listen, c.server.listenHost, c.server.listenPort); !s) {
            error = "--listen " + s.message();
        }
    }
    if (!o.serial.empty()) c.merlin.device = o.serial == "none" ? std::string() : o.serial;
    if (o.baud > 0) c.merlin.baud = o.baud;
    if (!o.detector.empty()) c.detector.name = o.detector;
    if (!o.recordDir.empty()) c.recorder.dir = o.recordDir;
    if (o.asFast) c.camera.asFastAsPossible = true;
    if (o.noLoop) c.camera.loop = false;
    if (!o.logLevel.empty()) c.logLevel = o.logLevel;
    if (o.headlessPrint) c.headlessPrint = true;
    if (o.noAuth) c.server.authRequired = false;
    if (o.insecurePlaintext) c.server.tls.enabled = false;
    if (!o.tlsCertDir.empty()) c.server.tls.certDir = o.tlsCertDir;
}

void setupLogging(const activelight::agent::AgentConfig& c, const std::string& format)
{
    // Logs go to stderr so --headless-print output on stdout stays machine-readable.
    auto logger = spdlog::stderr_color_mt("agent");
    spdlog::set_default_logger(logger);
    if (format == "json") {
        spdlog::set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l","msg":"%v"})", spdlog::pattern_time_type::utc);
    } else {
        spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%f %^%l%$ %v", spdlog::pattern_time_type::utc);
    }
    spdlog::set_level(spdlog::level::from_str(c.logLevel));
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"activelight-agent: rover agent (camera capture, obstacle detection, MERLIN link, "
                 "safety supervisor, console server). See docs/agent.md."};
    Overrides o;
    app.add_option("--config,-c", o.config, "YAML or JSON config file (resources/config/agent.yaml)");
    app.add_option("--source,-s", o.source, "camera: http://.../video.cgi, FILE, CLIP_DIR, /dev/videoN, sim://NAME");
    app.add_option("--listen,-l", o.listen, "console server address HOST:PORT (port 0 = any)");
    app.add_option("--serial", o.serial, "MERLIN serial device ('none' = no rover)");
    app.add_option("--baud", o.baud, "serial baud rate")->check(CLI::Range(1200, 4000000));
    app.add_option("--detector,-d", o.detector, "detector: lattice, camshift, flow, boundary, template");
    app.add_option("--record-dir", o.recordDir, "folder for recorded clips");
    app.add_flag("--as-fast-as-possible", o.asFast, "files and clips: do not pace, drop no frame");
    app.add_flag("--no-loop", o.noLoop, "files and clips: exit at the end instead of looping");
    app.add_option("--log-level", o.logLevel, "trace, debug, info, warn, error, off");
    app.add_option("--log-format", o.logFormat, "text or json (structured, one object per line)")
        ->check(CLI::IsMember({"text", "json"}));
    app.add_flag("--headless-print", o.headlessPrint, "print one line per detection on stdout");
    app.add_flag("--no-auth", o.noAuth, "accept consoles without authentication (loopback only)");
    app.add_flag("--insecure-plaintext", o.insecurePlaintext,
                 "no TLS on the console link (server.tls.enabled: false; loopback only)");
    app.add_option("--tls-cert-dir", o.tlsCertDir,
                   "folder of the agent's TLS certificate and key (server.tls.cert_dir)");
    app.add_flag("--print-fingerprint", o.printFingerprint,
                 "print the TLS certificate's SHA-256 fingerprint (creating it if needed) and exit");
    app.add_option("--run-for", o.runFor, "exit after this many seconds (0 = run until SIGTERM)")
        ->check(CLI::Range(0.0, 1e7));
    CLI11_PARSE(app, argc, argv);

    activelight::agent::AgentConfig config;
    if (!o.config.empty()) {
        auto loaded = activelight::agent::loadConfig(o.config, false);
        if (!loaded) {
            std::fprintf(stderr, "activelight-agent: %s\n", loaded.error().c_str());
            return 2;
        }
        config = *loaded;
    } else {
        config.server.authRequired = false;  // no config: loopback development defaults
    }
    std::string error;
    applyOverrides(o, config, error);
    if (error.empty()) {
        if (auto s = config.validate(); !s) {
            error = (o.config.empty() ? std::string() : o.config + " (with command-line overrides): ") + s.message();
        }
    }
    if (!error.empty()) {
        std::fprintf(stderr, "activelight-agent: %s\n", error.c_str());
        return 2;
    }
    if (o.printFingerprint) {
        const std::string dir =
            config.server.tls.certDir.empty() ? activelight::agent::defaultTlsStateDir() : config.server.tls.certDir;
        auto id = activelight::agent::loadOrCreateTlsIdentity(dir, "activelight-agent " + config.roverName);
        if (!id) {
            std::fprintf(stderr, "activelight-agent: %s\n", id.error().c_str());
            return 2;
        }
        std::printf("%s\n", id->fingerprint.c_str());
        return 0;
    }
    setupLogging(config, o.logFormat);

    const int signalFd = blockTerminationSignals();
    if (signalFd < 0) {
        std::perror("activelight-agent: signalfd");
        return 1;
    }
    QCoreApplication qapp(argc, argv);
    std::signal(SIGPIPE, SIG_IGN);
    activelight::agent::Agent agent(config);
    if (auto s = agent.start(); !s) {
        spdlog::critical("{}", s.message());
        return 1;
    }
    // Tests and scripts read the actual port from this line.
    std::fprintf(stderr, "activelight-agent: listening on port %u\n", static_cast<unsigned>(agent.serverPort()));
    std::fflush(stderr);
    QSocketNotifier signalNotifier(signalFd, QSocketNotifier::Read);
    QObject::connect(&signalNotifier, &QSocketNotifier::activated, [&] {
        signalfd_siginfo info{};
        if (::read(signalFd, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) {
            return;
        }
        spdlog::info("agent: signal {}, shutting down", info.ssi_signo);
        agent.shutdown();
        qapp.quit();
    });
    QObject::connect(&agent, &activelight::agent::Agent::sourceFinished, [&] {
        spdlog::info("agent: source finished");
        agent.shutdown();
        qapp.quit();
    });
    if (o.runFor > 0.0) {
        QTimer::singleShot(static_cast<int>(o.runFor * 1000), [&] {
            agent.shutdown();
            qapp.quit();
        });
    }
    const int rc = QCoreApplication::exec();
    agent.shutdown();
    return rc;
}
