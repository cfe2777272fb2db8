// The agent's configuration file (YAML or JSON, see docs/agent.md): typed
// values with defaults, loading with validation that names the key and the
// allowed range, and the listen-address parser shared with the command line.
#pragma once

#include "activelight/agent/auth_limiter.h"
#include "activelight/agent/supervisor.h"
#include "activelight/base/status.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace activelight::agent {

struct CameraConfig {
    std::string source = "sim://demo";  // http(s)://, file path, clip folder, /dev/videoN, sim://NAME
    // Axis/VAPIX and sim settings; for http sources they are added to the URL query.
    int width = 320;                   // pixels (320x240, 640x480 or 1024x768)
    int height = 240;
    double fps = 5.0;                  // 1-30
    int compression = 30;              // 0-100 (Axis: higher = smaller JPEG)
    int colourLevel = 100;             // 0-100
    bool vapixQuery = true;            // append resolution/fps/compression/color to Axis URLs
    bool asFastAsPossible = false;     // files and clips: do not pace at their frame rate
    bool loop = true;                  // files and clips: start again at the end
    int openTimeoutMs = 3000;          // connect + first frame
    int readTimeoutMs = 2000;          // a stalled stream is abandoned after this
    int reconnectMinMs = 200;          // backoff starts here and doubles
    int reconnectMaxMs = 3000;         // up to this cap
};

struct DetectorConfig {
    std::string name = "lattice";
    int calibrationFrames = 10;        // first N frames after start or size change
    std::string rigCalibration;        // optional RigCalibration file (metric heights)
    std::map<std::string, std::string> params;  // detector parameter overrides (text form)
    int segmentedJpegQuality = 70;     // 1-100
    // The background-subtracted view is sent reduced by a whole factor to at
    // most this width (0 = the frame's size): a 640x480 frame's view is
    // encoded at 320x240, a quarter of the JPEG work.
    int segmentedMaxWidth = 320;       // 0 or 64-4096
};

struct OperatorKey {
    std::string name;
    std::string key;  // raw key bytes (config: hex, at least 16 bytes)
};

// Transport security of the console link (docs/security.md).
struct TlsConfig {
    bool enabled = true;               // false = plaintext, only allowed on loopback
    std::string certDir;               // agent certificate + key; empty = defaultTlsStateDir()
    int handshakeTimeoutMs = 5000;     // a TLS handshake not finished by then is dropped
};

struct ServerConfig {
    std::string listenHost = "127.0.0.1";
    std::uint16_t listenPort = 7400;   // 0 = any free port (reported in the log)
    bool authRequired = true;          // "auth: none" only allowed on loopback
    std::vector<OperatorKey> operators;
    std::int64_t sendBufferCapBytes = 1 << 20;  // skip frames for a console above this
    int maxConnections = 8;
    int statusPeriodMs = 1000;
    TlsConfig tls;
    int loginTimeoutMs = 5000;         // Hello + Auth must be done within this of connecting
    double configSetRatePerS = 10.0;   // sustained ConfigSet rate per connection (token bucket)
    int configSetBurst = 20;           // ConfigSets accepted at once before the rate applies
    AuthLimitParams authLimit;         // failed logins per source address -> refused connections
    int driveMaxAgeMs = 200;           // a Drive sent longer ago than this (agent clock) is refused
};

struct MerlinConfig {
    std::string device;                // serial device; empty = no rover (link down)
    int baud = 115200;
    int sendRateHz = 20;               // drive/heartbeat rate
    int telemetryTimeoutMs = 500;      // link down when telemetry is older
    int reconnectMs = 500;
};

struct RecorderConfig {
    std::string dir = "recordings";    // clips are created below this folder
};

struct AgentConfig {
    std::string roverName = "merlin";
    CameraConfig camera;
    DetectorConfig detector;
    ServerConfig server;
    MerlinConfig merlin;
    SupervisorParams safety;
    RecorderConfig recorder;
    std::string logLevel = "info";     // trace, debug, info, warn, error
    bool headlessPrint = false;        // print one line per detection on stdout

    // Checks every value; the error names the key and the allowed range.
    Status validate() const;
};

// Reads a YAML or JSON file (JSON is read as YAML). Unknown keys are errors
// so that typos do not silently fall back to defaults. With `crossCheck`
// false only each key's own type and range are checked, so that command-line
// overrides can complete the file before AgentConfig::validate().
Expected<AgentConfig> loadConfig(const std::string& path, bool crossCheck = true);
// Same from text; `origin` names the source in error messages.
Expected<AgentConfig> parseConfig(const std::string& text, const std::string& origin,
                                  bool crossCheck = true);

// "HOST:PORT" (IPv6 as "[::1]:PORT").
Status parseListen(const std::string& text, std::string& host, std::uint16_t& port);
// True for 127.0.0.0/8, ::1 and "localhost".
bool isLoopbackHost(const std::string& host);

// Parses hex text into bytes; error for odd length or non-hex characters.
Expected<std::string> fromHex(const std::string& hex);

}  // namespace activelight::agent
