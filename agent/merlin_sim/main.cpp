// activelight-merlin-sim: the C167 end of the MERLIN serial link on a
// pseudo-terminal. Parses the agent's packets, runs the motor model with its
// own watchdog, sends telemetry, and logs every packet with a timestamp.
#include "activelight/agent/merlin/protocol.h"
#include "rover_model.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <random>
#include <sstream>
#include <string>
#include <termios.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

namespace merlin = activelight::agent::merlin;
using activelight::merlin_sim::RoverModel;
using activelight::merlin_sim::RoverModelParams;

volatile std::sig_atomic_t gStop = 0;
volatile std::sig_atomic_t gMuted = 0;
void onSignal(int) { gStop = 1; }
// SIGUSR1 toggles the telemetry transmitter: a C167 whose TX line is cut.
void onMute(int) { gMuted = gMuted == 0 ? 1 : 0; }

std::int64_t steadyUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}
// Log timestamps use the system clock so tests can compare them with their own.
std::int64_t systemUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

struct Options {
    std::string device;
    std::string logPath;
    double telemetryHz = 20.0;
    bool noise = false;
    bool quiet = false;
    RoverModelParams model;
};

// Opens the serial device raw and non-blocking; -1 when it is not there (yet).
int openSerial(const std::string& path)
{
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd < 0) {
        return -1;
    }
    termios tio{};
    if (::tcgetattr(fd, &tio) == 0) {
        ::cfmakeraw(&tio);
        ::tcsetattr(fd, TCSANOW, &tio);
    }
    return fd;
}

class Logger {
public:
    Logger(const std::string& path, bool quiet) : quiet_(quiet)
    {
        if (!path.empty()) {
            file_ = std::fopen(path.c_str(), "a");
        }
    }
    ~Logger()
    {
        if (file_ != nullptr) {
            std::fclose(file_);
        }
    }
    bool ok(const std::string& path) const { return path.empty() || file_ != nullptr; }
    void line(const std::string& text)
    {
        const std::string out = std::to_string(systemUs()) + " " + text + "\n";
        if (file_ != nullptr) {
            std::fputs(out.c_str(), file_);
            std::fflush(file_);
        }
        if (!quiet_) {
            std::fputs(out.c_str(), stdout);
            std::fflush(stdout);
        }
    }

private:
    FILE* file_ = nullptr;
    bool quiet_ = false;
};

std::string describe(const merlin::Packet& packet)
{
    std::ostringstream s;
    s << "rx " << merlin::toString(packet.type) << " seq=" << packet.sequence;
    if (packet.type == merlin::PacketType::Drive) {
        if (auto cmd = merlin::decodeDrivePayload(packet.payload)) {
            s << " speed=" << cmd->speedMps << " steering=" << cmd->steeringRad;
        } else {
            s << " malformed";
        }
    } else {
        s << " speed=0 steering=0";
    }
    return s.str();
}

// Garbage, then a packet cut short: what a noisy line looks like to the agent.
std::string noiseBurst(std::mt19937& rng, std::uint16_t seq, const merlin::Telemetry& t)
{
    std::string out;
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> count(1, 40);
    for (int i = count(rng); i > 0; --i) {
        out.push_back(static_cast<char>(byte(rng)));
    }
    const std::string packet = merlin::encodeTelemetry(seq, t);
    out += packet.substr(0, packet.size() / 2);
    return out;
}

void writeAll(int fd, const std::string& data)
{
    std::size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n <= 0) {
            return;  // a full pty buffer drops telemetry, as a UART overrun would
        }
        done += static_cast<std::size_t>(n);
    }
}

// A line's quiet time inside a packet after which the packet counts as cut short.
constexpr std::int64_t kInterByteTimeoutUs = 20'000;

void applyPacket(const merlin::Packet& packet, RoverModel& model, Logger& log)
{
    const bool applied = model.onPacket(packet, steadyUs());
    log.line(describe(packet) + (applied ? "" : " ignored"));
}

// Reads what is available; returns false when the device went away.
bool readPackets(int fd, merlin::PacketParser& parser, RoverModel& model, Logger& log)
{
    char buf[256];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        return false;
    }
    if (n < 0) {
        return true;
    }
    for (const auto& packet : parser.feed(std::string_view(buf, static_cast<std::size_t>(n)))) {
        applyPacket(packet, model, log);
    }
    return true;
}

// One line whenever the parser threw something away, with its running totals.
void logParserStats(const merlin::ParserStats& now, merlin::ParserStats& logged, Logger& log)
{
    if (now.garbageBytes == logged.garbageBytes && now.crcErrors == logged.crcErrors &&
        now.badLength == logged.badLength && now.unknownType == logged.unknownType) {
        return;
    }
    logged = now;
    log.line("parser garbage=" + std::to_string(now.garbageBytes) + " crc_errors=" + std::to_string(now.crcErrors) +
             " bad_length=" + std::to_string(now.badLength) + " unknown_type=" + std::to_string(now.unknownType) +
             " packets=" + std::to_string(now.packets));
}

int run(const Options& opt)
{
    Logger log(opt.logPath, opt.quiet);
    if (!log.ok(opt.logPath)) {
        std::fprintf(stderr, "activelight-merlin-sim: cannot open log file '%s'\n", opt.logPath.c_str());
        return 2;
    }
    RoverModel model(opt.model);
    merlin::PacketParser parser;
    std::mt19937 rng(1);
    const auto telemetryPeriodUs = static_cast<std::int64_t>(1e6 / opt.telemetryHz);
    std::int64_t nextTelemetry = steadyUs();
    std::uint16_t txSeq = 0;
    std::int64_t lastRxUs = 0;
    merlin::ParserStats loggedStats;
    int fd = -1;
    log.line("start device=" + opt.device);
    while (gStop == 0) {
        if (fd < 0) {
            fd = openSerial(opt.device);
            if (fd < 0) {
                // The watchdog is a timer on the C167, not tied to the UART:
                // it trips on time (and is logged) while the line is gone too.
                if (model.advance(steadyUs())) {
                    log.line("watchdog trip motors=0");
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
                continue;
            }
            parser.reset();
            log.line("open device=" + opt.device);
        }
        pollfd pfd{fd, POLLIN, 0};
        const int waitMs = static_cast<int>(std::clamp<std::int64_t>((nextTelemetry - steadyUs()) / 1000, 0, 5));
        ::poll(&pfd, 1, waitMs);
        if ((pfd.revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
            if (!readPackets(fd, parser, model, log)) {
                log.line("closed device=" + opt.device);
                ::close(fd);
                fd = -1;
                continue;
            }
            lastRxUs = steadyUs();
        }
        const std::int64_t now = steadyUs();
        if (parser.pendingBytes() > 0 && now - lastRxUs > kInterByteTimeoutUs) {
            // The line went quiet inside a packet: it was truncated (or its
            // header was garbage); rescan the held bytes (docs/merlin-protocol.md).
            for (const auto& packet : parser.abandonPartial()) {
                applyPacket(packet, model, log);
            }
        }
        logParserStats(parser.stats(), loggedStats, log);
        if (model.advance(now)) {
            log.line("watchdog trip motors=0");
        }
        if (now >= nextTelemetry) {
            nextTelemetry += telemetryPeriodUs;
            if (nextTelemetry < now) {
                nextTelemetry = now + telemetryPeriodUs;
            }
            if (gMuted != 0) {
                continue;
            }
            const merlin::Telemetry t = model.telemetry();
            std::string out = opt.noise && txSeq % 5 == 0 ? noiseBurst(rng, txSeq, t) : std::string();
            out += merlin::encodeTelemetry(txSeq++, t);
            writeAll(fd, out);
        }
    }
    log.line("exit");
    if (fd >= 0) {
        ::close(fd);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"activelight-merlin-sim: simulated MERLIN C167 controller on a serial device "
                 "or pseudo-terminal (see docs/merlin-protocol.md)"};
    Options opt;
    app.add_option("--device,-d", opt.device, "serial device or pty path to open")->required();
    app.add_option("--log", opt.logPath, "append one timestamped line per received packet and event");
    app.add_option("--telemetry-hz", opt.telemetryHz, "telemetry rate")->check(CLI::Range(1.0, 200.0));
    app.add_option("--watchdog-ms", opt.model.watchdogMs, "zero the motors this long after the last valid packet")
        ->check(CLI::Range(10, 10000));
    app.add_option("--max-speed", opt.model.maxSpeedMps, "motor speed limit, m/s")->check(CLI::Range(0.1, 10.0));
    app.add_option("--accel", opt.model.accelMps2, "acceleration limit, m/s^2")->check(CLI::Range(0.05, 20.0));
    app.add_option("--decel", opt.model.decelMps2, "deceleration limit, m/s^2")->check(CLI::Range(0.05, 50.0));
    app.add_option("--steering-rate", opt.model.steeringRateRadS, "servo slew rate, rad/s")
        ->check(CLI::Range(0.05, 20.0));
    std::vector<double> ultrasonic;
    app.add_option("--ultrasonic", ultrasonic,
                   "four fixed ultrasonic ranges in metres (FL FR RL RR; negative = no echo)")
        ->expected(4);
    app.add_flag("--noise", opt.noise, "prefix every fifth telemetry packet with garbage and a truncated packet");
    app.add_flag("--quiet,-q", opt.quiet, "do not echo the log on stdout");
    CLI11_PARSE(app, argc, argv);
    for (std::size_t i = 0; i < ultrasonic.size() && i < opt.model.ultrasonicM.size(); ++i) {
        opt.model.ultrasonicM[i] = ultrasonic[i];
    }
    std::signal(SIGTERM, onSignal);
    std::signal(SIGINT, onSignal);
    std::signal(SIGPIPE, SIG_IGN);
    std::signal(SIGUSR1, onMute);
    return run(opt);
}
