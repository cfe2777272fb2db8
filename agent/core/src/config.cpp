// Loading and validating the agent configuration file.
#include "activelight/agent/config.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace activelight::agent {

namespace {

// Reads typed values from one mapping; the first problem is kept with its key path.
class Section {
public:
    Section(const YAML::Node& node, std::string path, std::string& error)
        : node_(node), path_(std::move(path)), error_(error)
    {
        if (node_ && !node_.IsNull() && !node_.IsMap() && error_.empty()) {
            error_ = key("") + " must be a mapping";
        }
    }

    std::string key(const std::string& name) const
    {
        return path_.empty() ? name : (name.empty() ? path_ : path_ + "." + name);
    }

    YAML::Node child(const std::string& name)
    {
        seen_.insert(name);
        return node_ && node_.IsMap() ? node_[name] : YAML::Node();
    }

    void getString(const std::string& name, std::string& out)
    {
        const YAML::Node n = child(name);
        if (!n || n.IsNull()) {
            return;
        }
        if (!n.IsScalar()) {
            fail(name, "must be a string");
            return;
        }
        out = n.Scalar();
    }

    void getBool(const std::string& name, bool& out)
    {
        const YAML::Node n = child(name);
        if (!n || n.IsNull()) {
            return;
        }
        try {
            out = n.as<bool>();
        } catch (const YAML::Exception&) {
            fail(name, "must be true or false, got '" + scalar(n) + "'");
        }
    }

    template <typename Number>
    void getNumber(const std::string& name, Number& out, double lo, double hi)
    {
        const YAML::Node n = child(name);
        if (!n || n.IsNull()) {
            return;
        }
        double value = 0.0;
        try {
            value = n.as<double>();
        } catch (const YAML::Exception&) {
            fail(name, "must be a number in [" + fmt(lo) + ", " + fmt(hi) + "], got '" +
                           scalar(n) + "'");
            return;
        }
        if (!std::isfinite(value) || value < lo || value > hi ||
            (std::is_integral_v<Number> && value != std::floor(value))) {
            fail(name, std::string("must be ") + (std::is_integral_v<Number> ? "an integer" : "a number") +
                           " in [" + fmt(lo) + ", " + fmt(hi) + "], got '" + scalar(n) + "'");
            return;
        }
        out = static_cast<Number>(value);
    }

    // Every key of the mapping must have been read.
    void rejectUnknown()
    {
        if (!node_ || !node_.IsMap() || !error_.empty()) {
            return;
        }
        for (const auto& entry : node_) {
            if (!entry.first.IsScalar()) {
                error_ = "keys of '" + (path_.empty() ? std::string("the top level") : path_) +
                         "' must be plain text";
                return;
            }
            const std::string name = entry.first.Scalar();
            if (seen_.count(name) == 0) {
                std::string known;
                for (const auto& s : seen_) {
                    known += (known.empty() ? "" : ", ") + s;
                }
                error_ = "unknown key '" + key(name) + "' (known: " + known + ")";
                return;
            }
        }
    }

    void fail(const std::string& name, const std::string& message)
    {
        if (error_.empty()) {
            error_ = key(name) + " " + message;
        }
    }

private:
    static std::string scalar(const YAML::Node& n) { return n.IsScalar() ? n.Scalar() : "<non-scalar>"; }
    static std::string fmt(double v)
    {
        std::ostringstream s;
        s << std::setprecision(12) << v;
        return s.str();
    }

    YAML::Node node_;
    std::string path_;
    std::string& error_;
    std::set<std::string> seen_;
};

void readCamera(Section s, CameraConfig& c)
{
    s.getString("source", c.source);
    std::string resolution = std::to_string(c.width) + "x" + std::to_string(c.height);
    s.getString("resolution", resolution);
    int w = 0;
    int h = 0;
    char x = 0;
    std::istringstream in(resolution);
    if (!(in >> w >> x >> h) || x != 'x' || w < 16 || h < 16 || w > 4096 || h > 4096) {
        s.fail("resolution", "must be WIDTHxHEIGHT (16-4096 each), got '" + resolution + "'");
    } else {
        c.width = w;
        c.height = h;
    }
    s.getNumber("fps", c.fps, 0.1, 120.0);
    s.getNumber("compression", c.compression, 0, 100);
    s.getNumber("colour_level", c.colourLevel, 0, 100);
    s.getBool("vapix_query", c.vapixQuery);
    s.getBool("as_fast_as_possible", c.asFastAsPossible);
    s.getBool("loop", c.loop);
    s.getNumber("open_timeout_ms", c.openTimeoutMs, 100, 60000);
    s.getNumber("read_timeout_ms", c.readTimeoutMs, 100, 60000);
    s.getNumber("reconnect_min_ms", c.reconnectMinMs, 10, 60000);
    s.getNumber("reconnect_max_ms", c.reconnectMaxMs, 10, 600000);
    s.rejectUnknown();
}

void readDetector(Section s, DetectorConfig& d)
{
    s.getString("name", d.name);
    s.getNumber("calibration_frames", d.calibrationFrames, 1, 1000);
    s.getString("rig_calibration", d.rigCalibration);
    s.getNumber("segmented_jpeg_quality", d.segmentedJpegQuality, 1, 100);
    s.getNumber("segmented_max_width", d.segmentedMaxWidth, 0, 4096);
    if (d.segmentedMaxWidth != 0 && d.segmentedMaxWidth < 64) {
        s.fail("segmented_max_width", "must be 0 (the frame's size) or in [64, 4096], got " +
                                          std::to_string(d.segmentedMaxWidth));
    }
    const YAML::Node params = s.child("params");
    if (params && !params.IsNull()) {
        if (!params.IsMap()) {
            s.fail("params", "must be a mapping of parameter name to value");
        } else {
            for (const auto& entry : params) {
                if (!entry.first.IsScalar()) {
                    s.fail("params", "parameter names must be plain text");
                    break;
                }
                if (!entry.second.IsScalar()) {
                    s.fail("params." + entry.first.Scalar(), "must be a scalar value");
                    break;
                }
                d.params[entry.first.Scalar()] = entry.second.Scalar();
            }
        }
    }
    s.rejectUnknown();
}

void readServer(Section s, ServerConfig& c, std::string& error)
{
    std::string listen = c.listenHost + ":" + std::to_string(c.listenPort);
    s.getString("listen", listen);
    if (Status st = parseListen(listen, c.listenHost, c.listenPort); !st) {
        s.fail("listen", st.message());
    }
    std::string auth = c.authRequired ? "hmac" : "none";
    s.getString("auth", auth);
    if (auth != "hmac" && auth != "none") {
        s.fail("auth", "must be 'hmac' or 'none', got '" + auth + "'");
    }
    c.authRequired = auth == "hmac";
    s.getNumber("send_buffer_cap_bytes", c.sendBufferCapBytes, 64 * 1024, 64 * 1024 * 1024);
    s.getNumber("max_connections", c.maxConnections, 1, 64);
    s.getNumber("status_period_ms", c.statusPeriodMs, 100, 10000);
    s.getNumber("login_timeout_ms", c.loginTimeoutMs, 500, 60000);
    s.getNumber("config_set_rate_per_s", c.configSetRatePerS, 0.1, 1000.0);
    s.getNumber("config_set_burst", c.configSetBurst, 1, 1000);
    s.getNumber("auth_failures_max", c.authLimit.maxFailures, 1, 1000);
    s.getNumber("auth_failure_window_ms", c.authLimit.windowMs, 1000, 86'400'000);
    s.getNumber("auth_block_ms", c.authLimit.blockMs, 100, 86'400'000);
    s.getNumber("auth_block_max_ms", c.authLimit.blockMaxMs, 100, 86'400'000);
    s.getNumber("drive_max_age_ms", c.driveMaxAgeMs, 20, 5000);
    Section tls(s.child("tls"), s.key("tls"), error);
    tls.getBool("enabled", c.tls.enabled);
    tls.getString("cert_dir", c.tls.certDir);
    tls.getNumber("handshake_timeout_ms", c.tls.handshakeTimeoutMs, 500, 60000);
    tls.rejectUnknown();
    const YAML::Node ops = s.child("operators");
    if (ops && !ops.IsNull()) {
        if (!ops.IsSequence()) {
            s.fail("operators", "must be a list of {name, key}");
        } else {
            for (std::size_t i = 0; i < ops.size() && error.empty(); ++i) {
                Section op(ops[i], s.key("operators[" + std::to_string(i) + "]"), error);
                OperatorKey key;
                std::string hex;
                op.getString("name", key.name);
                op.getString("key", hex);
                op.rejectUnknown();
                auto bytes = fromHex(hex);
                if (key.name.empty()) {
                    op.fail("name", "must not be empty");
                } else if (!bytes || bytes->size() < 16) {
                    op.fail("key", "must be at least 32 hex digits (16 bytes)");
                } else {
                    key.key = *bytes;
                    c.operators.push_back(key);
                }
            }
        }
    }
    s.rejectUnknown();
}

void readMerlin(Section s, MerlinConfig& m)
{
    s.getString("device", m.device);
    s.getNumber("baud", m.baud, 1200, 4000000);
    s.getNumber("send_rate_hz", m.sendRateHz, 5, 100);
    s.getNumber("telemetry_timeout_ms", m.telemetryTimeoutMs, 100, 5000);
    s.getNumber("reconnect_ms", m.reconnectMs, 50, 60000);
    s.rejectUnknown();
}

void readSafety(Section s, SupervisorParams& p)
{
    s.getNumber("deadman_ms", p.deadmanMs, 50, 2000);
    s.getNumber("camera_timeout_ms", p.cameraTimeoutMs, 50, 5000);
    s.getNumber("max_speed_mps", p.maxSpeedMps, 0.0, 5.0);
    s.getNumber("max_reverse_mps", p.maxReverseMps, 0.0, 5.0);
    s.getNumber("max_steering_rad", p.maxSteeringRad, 0.0, 1.0);
    s.getBool("require_detector", p.requireDetector);
    s.getNumber("ultrasonic_stop_m", p.ultrasonicStopM, 0.0, 5.0);
    s.getNumber("stall_stop_ms", p.stallStopMs, 40, 2000);
    s.rejectUnknown();
}

}  // namespace

Expected<std::string> fromHex(const std::string& hex)
{
    if (hex.size() % 2 != 0) {
        return Status::error("hex text has an odd number of digits");
    }
    std::string out;
    out.reserve(hex.size() / 2);
    const auto digit = [](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        return -1;
    };
    for (std::size_t i = 0; i < hex.size(); i += 2) {
        const int hi = digit(hex[i]);
        const int lo = digit(hex[i + 1]);
        if (hi < 0 || lo < 0) {
            return Status::error("hex text has a non-hex character");
        }
        out.push_back(static_cast<char>(hi * 16 + lo));
    }
    return out;
}

bool isLoopbackHost(const std::string& host)
{
    // A strict parse: "127.0.0.1.example.org" is a host name, not loopback.
    if (host == "localhost") {
        return true;
    }
    in_addr v4{};
    if (::inet_pton(AF_INET, host.c_str(), &v4) == 1) {
        return (ntohl(v4.s_addr) >> 24) == 127;
    }
    in6_addr v6{};
    if (::inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
        if (IN6_IS_ADDR_LOOPBACK(&v6)) {
            return true;
        }
        return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
    }
    return false;
}

Status parseListen(const std::string& text, std::string& host, std::uint16_t& port)
{
    std::string h;
    std::string p;
    if (!text.empty() && text.front() == '[') {
        const auto close = text.find(']');
        if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
            return Status::error("must be HOST:PORT or [IPV6]:PORT, got '" + text + "'");
        }
        h = text.substr(1, close - 1);
        p = text.substr(close + 2);
    } else {
        const auto colon = text.rfind(':');
        if (colon == std::string::npos || colon == 0) {
            return Status::error("must be HOST:PORT, got '" + text + "'");
        }
        h = text.substr(0, colon);
        p = text.substr(colon + 1);
    }
    if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos ||
        std::stoi(p) > 65535) {
        return Status::error("port must be an integer in [0, 65535], got '" + p + "'");
    }
    host = h;
    port = static_cast<std::uint16_t>(std::stoi(p));
    return Status::ok();
}

Status AgentConfig::validate() const
{
    if (Status s = safety.validate(); !s) {
        return s;
    }
    if (camera.source.empty()) {
        return Status::error("camera.source must not be empty");
    }
    if (camera.reconnectMaxMs < camera.reconnectMinMs) {
        return Status::error("camera.reconnect_max_ms must be >= camera.reconnect_min_ms");
    }
    if (server.authLimit.blockMaxMs < server.authLimit.blockMs) {
        return Status::error("server.auth_block_max_ms must be >= server.auth_block_ms (" +
                             std::to_string(server.authLimit.blockMs) + "), got " +
                             std::to_string(server.authLimit.blockMaxMs));
    }
    if (!server.tls.enabled && !isLoopbackHost(server.listenHost)) {
        return Status::error("server.tls.enabled: false (plaintext, --insecure-plaintext) is only "
                             "allowed when server.listen is a loopback address, got '" +
                             server.listenHost + "'");
    }
    if (!server.authRequired && !isLoopbackHost(server.listenHost)) {
        return Status::error("server.auth: none is only allowed when server.listen is a loopback "
                             "address, got '" + server.listenHost + "'");
    }
    if (server.authRequired && server.operators.empty()) {
        return Status::error("server.operators must list at least one operator when server.auth "
                             "is 'hmac'");
    }
    static const std::set<std::string> levels{"trace", "debug", "info", "warn", "error", "off"};
    if (levels.count(logLevel) == 0) {
        return Status::error("log_level must be one of trace, debug, info, warn, error, off; got '" +
                             logLevel + "'");
    }
    return Status::ok();
}

static Expected<AgentConfig> readConfig(const YAML::Node& root, const std::string& origin, bool crossCheck);

Expected<AgentConfig> parseConfig(const std::string& text, const std::string& origin, bool crossCheck)
{
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        return Status::error(origin + ": not valid YAML/JSON: " + e.what());
    }
    try {
        return readConfig(root, origin, crossCheck);
    } catch (const YAML::Exception& e) {
        // A backstop: every read above checks node types, so this names the
        // position of anything the checks missed rather than aborting.
        return Status::error(origin + ": unexpected YAML structure: " + e.what());
    }
}

static Expected<AgentConfig> readConfig(const YAML::Node& root, const std::string& origin, bool crossCheck)
{
    AgentConfig config;
    std::string error;
    Section top(root, "", error);
    top.getString("rover_name", config.roverName);
    top.getString("log_level", config.logLevel);
    top.getBool("headless_print", config.headlessPrint);
    readCamera(Section(top.child("camera"), "camera", error), config.camera);
    readDetector(Section(top.child("detector"), "detector", error), config.detector);
    readServer(Section(top.child("server"), "server", error), config.server, error);
    readMerlin(Section(top.child("merlin"), "merlin", error), config.merlin);
    readSafety(Section(top.child("safety"), "safety", error), config.safety);
    Section rec(top.child("recorder"), "recorder", error);
    rec.getString("dir", config.recorder.dir);
    rec.rejectUnknown();
    top.rejectUnknown();
    if (!error.empty()) {
        return Status::error(origin + ": " + error);
    }
    if (Status s = crossCheck ? config.validate() : config.safety.validate(); !s) {
        return Status::error(origin + ": " + s.message());
    }
    return config;
}

Expected<AgentConfig> loadConfig(const std::string& path, bool crossCheck)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Status::error("cannot open config file '" + path + "'");
    }
    constexpr std::streamsize kMaxBytes = 1 << 20;
    std::string text(static_cast<std::size_t>(kMaxBytes) + 1, '\0');
    in.read(text.data(), kMaxBytes + 1);
    if (in.gcount() > kMaxBytes) {
        return Status::error("config file '" + path + "' is larger than 1 MiB");
    }
    text.resize(static_cast<std::size_t>(in.gcount()));
    return parseConfig(text, path, crossCheck);
}

}  // namespace activelight::agent
