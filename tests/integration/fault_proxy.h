// A loopback TCP proxy between a test console and the agent for the network
// fault tests: it forwards the console's frames whole, and can delay, stall
// or drop them; it records every byte the console sent and when each frame
// was handed to the agent.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace activelight::itest {

// One console frame as the proxy handed it to the agent (or dropped it).
struct ForwardedFrame {
    std::int64_t us = 0;   // system clock, microseconds since the epoch
    bool dropped = false;
    bool drive = false;    // an Envelope carrying a Drive
    double speed = 0.0;
    bool deadman = false;
};

class FaultProxy {
public:
    // Listens on 127.0.0.1 (OS-chosen port) and connects each accepted console
    // to 127.0.0.1:agentPort. One console at a time. `framed`: the console
    // speaks the plaintext framing and its frames are the unit of delay and
    // loss; otherwise (TLS) each chunk read from the console is.
    explicit FaultProxy(int agentPort, bool framed = true);
    ~FaultProxy();
    FaultProxy(const FaultProxy&) = delete;
    FaultProxy& operator=(const FaultProxy&) = delete;

    int port() const { return port_; }

    // Healthy: every frame goes on at once (held frames are released first).
    void pass();
    // Every frame from now on is handed on `d` after it arrived, in order.
    void delay(std::chrono::milliseconds d);
    // Frames from now on are held until pass()/delay().
    void stall();
    // Frames from now on are dropped with this probability (seeded).
    void drop(double probability, unsigned seed);
    // Flips bit `bit` of byte `index` of the next chunk the console sends
    // that is longer than `index` (whatever the framing: TLS records too).
    void flipNext(std::size_t index, int bit);
    bool flipPending() const;

    std::vector<ForwardedFrame> frames() const;
    // Every byte the current and earlier consoles sent, as received.
    std::string consoleBytes() const;
    void clearRecords();

private:
    enum class Mode { Pass, Delay, Stall, Drop };
    struct Pending {
        std::int64_t releaseUs;  // steady clock; INT64_MAX while stalled
        std::string frame;
    };

    void run();
    void serve(int client);
    bool pump(int from, int to, std::string& buffer, bool upstream);
    void queueFrames(std::string& buffer);
    bool releaseDue(int upstream);
    int pollTimeoutMs() const;
    void record(const std::string& frame, bool dropped);

    int listenFd_ = -1;
    int port_ = 0;
    int agentPort_ = 0;
    bool framed_ = true;
    int wakeRead_ = -1;
    int wakeWrite_ = -1;
    std::thread thread_;

    mutable std::mutex mutex_;  // guards everything below
    bool stop_ = false;
    Mode mode_ = Mode::Pass;
    std::int64_t delayUs_ = 0;
    double dropProbability_ = 0.0;
    std::mt19937 rng_;
    std::optional<std::pair<std::size_t, int>> flip_;
    std::deque<Pending> pending_;
    std::vector<ForwardedFrame> frames_;
    std::string consoleBytes_;
};

}  // namespace activelight::itest
