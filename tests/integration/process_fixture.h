// Shared fixtures of the agent integration tests: child processes (agent,
// merlin-sim, socat, ffmpeg), a blocking console client speaking the real
// framing, and a reader of merlin-sim's timestamped log.
#pragma once

#include "activelight.pb.h"

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace activelight::itest {

// The operator key every integration test configures: hex for the agent's
// config file, the raw bytes for the client's HMAC.
inline const std::string kKey = "00112233445566778899aabbccddeeff";
inline const std::string kKeyBytes("\x00\x11\x22\x33\x44\x55\x66\x77\x88\x99\xaa\xbb\xcc\xdd\xee\xff", 16);
// Agent config: HMAC authentication with `name` as the one operator (key kKey).
std::string operatorsYaml(const std::string& name);

std::int64_t systemUs();
std::string readFile(const std::string& path);
// Polls `pred` every 10 ms until it holds or `timeout` passes.
bool waitFor(const std::function<bool()>& pred, std::chrono::milliseconds timeout);
// A TCP port that was free a moment ago (bound on 127.0.0.1 and released).
int freeTcpPort();

// A child process with stdout/stderr captured to files in `dir`.
class Process {
public:
    Process(std::string name, std::vector<std::string> argv, const std::string& dir);
    ~Process();
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

    int pid() const { return pid_; }
    bool running();
    void signal(int sig);
    // Sends SIGTERM (then SIGKILL after `grace`) and reaps; returns the exit status.
    int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
    // Waits for exit; nullopt on timeout. Exit code, or 128 + signal.
    std::optional<int> wait(std::chrono::milliseconds timeout);
    std::string stdoutText() const { return readFile(outPath_); }
    std::string stderrText() const { return readFile(errPath_); }

private:
    std::string name_;
    std::string outPath_;
    std::string errPath_;
    int pid_ = -1;
    std::optional<int> status_;
};

// A scratch folder removed at the end of the test.
class TempDir {
public:
    TempDir();
    ~TempDir();
    const std::string& path() const { return path_; }
    std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

// Blocking console client over the real framing (common/net), plaintext
// (agents started with --insecure-plaintext); TlsClient (tls_client.h) is the
// same over TLS.
class Client {
public:
    Client() = default;
    virtual ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;
    virtual bool connect(int port, std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));
    virtual void close();
    bool send(proto::Envelope envelope);          // sets the next sequence number
    bool sendRaw(const std::string& bytes);       // exactly these bytes
    // Next envelope (any type) within `timeout`; nullopt on timeout or close.
    std::optional<proto::Envelope> receive(std::chrono::milliseconds timeout);
    // Skips other messages until one of `kind` arrives.
    std::optional<proto::Envelope> receiveKind(proto::Envelope::MessageCase kind,
                                               std::chrono::milliseconds timeout);
    // True once the agent closed the connection.
    bool closedByPeer(std::chrono::milliseconds timeout);

    // Hello (+ Auth with `key` when given). Returns the agent's Hello.
    std::optional<proto::Hello> handshake(const std::string& operatorName = "tester",
                                          const std::string& key = "");
    bool takeControl(bool force = false);
    bool drive(double speed, double steering, bool deadman = true);
    std::uint64_t nextSequence() const { return sequence_ + 1; }
    void setSequence(std::uint64_t s) { sequence_ = s; }
    // IPv4 source address of the next connect (any of 127.0.0.0/8 on loopback).
    void setSourceAddress(const std::string& ipv4) { source_ = ipv4; }
    // Added to Drive.sent_time_us (a console whose clock estimate is off).
    void setDriveTimeShift(std::int64_t us) { driveTimeShiftUs_ = static_cast<std::uint64_t>(us); }

protected:
    // Transport hooks: plain socket calls here, TLS records in TlsClient.
    virtual long writeSome(const char* data, std::size_t size);
    virtual long readSome(char* data, std::size_t size);
    virtual bool hasBufferedInput() const { return false; }
    // What the operator's HMAC covers besides the nonce (the agent certificate's SHA-256 on TLS).
    virtual std::string channelBinding() const { return {}; }
    int fd_ = -1;

private:
    std::string source_;
    std::uint64_t driveTimeShiftUs_ = 0;  // two's complement: a negative shift wraps back
    std::uint64_t sequence_ = 0;
    std::uint64_t driveSequence_ = 0;
    std::string buffer_;
    bool peerClosed_ = false;
};

// One line of merlin-sim's log: "<us> rx <type> seq=N speed=S steering=A".
struct SerialEvent {
    std::int64_t us = 0;
    std::string type;  // drive, stop, heartbeat, watchdog
    double speed = 0.0;
};
// The only thing between the operator and motion is a fresh command
// (AWAITING_COMMAND, C167_WATCHDOG or AGENT_STALLED).
bool onlyAwaitingCommand(const proto::Status& status);

std::vector<SerialEvent> readSerialLog(const std::string& path);
// First event at or after `fromUs` whose commanded speed is zero (stop,
// heartbeat or zero drive); nullopt when none.
std::optional<SerialEvent> firstZeroAfter(const std::vector<SerialEvent>& events, std::int64_t fromUs);
// Last drive with non-zero speed; nullopt when none.
std::optional<SerialEvent> lastMotion(const std::vector<SerialEvent>& events);

// Paths of the binaries under test (compile definitions).
std::string agentBinary();
std::string merlinSimBinary();

// A socat pty pair + activelight-merlin-sim on one end.
struct SerialRig {
    explicit SerialRig(const TempDir& dir, std::vector<std::string> simArgs = {});
    std::string agentEnd;
    std::string simLog;
    std::unique_ptr<Process> socat;
    std::unique_ptr<Process> sim;
};

// An MJPEG AVI made by ffmpeg's test source (created once per process).
std::string testVideo();

// Starts activelight-agent with a config written to dir/agent.yaml; waits for
// its port line. `extraYaml` is appended to a loopback, no-auth base config.
// The agent runs plaintext (--insecure-plaintext) unless `extraArgs` holds
// --tls-cert-dir or the YAML has a tls section; then `fingerprint` is the
// certificate fingerprint it logged.
struct AgentProcess {
    AgentProcess(const TempDir& dir, const std::string& source, const std::string& serial,
                 const std::string& extraYaml = "", std::vector<std::string> extraArgs = {});
    int port = 0;
    std::string fingerprint;
    std::unique_ptr<Process> process;
};

}  // namespace activelight::itest
