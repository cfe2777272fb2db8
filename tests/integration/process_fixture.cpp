// Implementation of the integration-test fixtures.
#include "process_fixture.h"

#include "activelight/net/auth.h"
#include "activelight/net/framing.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

namespace activelight::itest {

using namespace std::chrono_literals;

std::string operatorsYaml(const std::string& name)
{
    return "server:\n  auth: hmac\n  operators:\n    - {name: " + name + ", key: " + kKey + "}\n";
}

std::int64_t systemUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string readFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

bool waitFor(const std::function<bool()>& pred, std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        if (pred()) {
            return true;
        }
        std::this_thread::sleep_for(10ms);
    }
    return pred();
}

int freeTcpPort()
{
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    socklen_t len = sizeof addr;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
    ::close(fd);
    return ntohs(addr.sin_port);
}

// ------------------------------------------------------------------ Process --

Process::Process(std::string name, std::vector<std::string> argv, const std::string& dir)
    : name_(std::move(name)), outPath_(dir + "/" + name_ + ".out"), errPath_(dir + "/" + name_ + ".err")
{
    // A restarted process reuses the names: drop the old output now, or a
    // reader could take the previous run's lines (its port) for this one's.
    ::unlink(outPath_.c_str());
    ::unlink(errPath_.c_str());
    pid_ = ::fork();
    if (pid_ == 0) {
        ::setpgid(0, 0);
        const int out = ::open(outPath_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err = ::open(errPath_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int devnull = ::open("/dev/null", O_RDONLY);
        ::dup2(devnull, 0);
        ::dup2(out, 1);
        ::dup2(err, 2);
        std::vector<char*> args;
        for (auto& a : argv) {
            args.push_back(a.data());
        }
        args.push_back(nullptr);
        ::execvp(args[0], args.data());
        ::_exit(127);
    }
}

Process::~Process() { stop(1000ms); }

bool Process::running() { return pid_ > 0 && !wait(0ms).has_value(); }

void Process::signal(int sig)
{
    if (pid_ > 0 && !status_) {
        ::kill(pid_, sig);
    }
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout)
{
    if (status_ || pid_ <= 0) {
        return status_;
    }
    const auto until = std::chrono::steady_clock::now() + timeout;
    do {
        int st = 0;
        if (::waitpid(pid_, &st, WNOHANG) == pid_) {
            status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
            return status_;
        }
        if (timeout.count() > 0) {
            std::this_thread::sleep_for(5ms);
        }
    } while (std::chrono::steady_clock::now() < until);
    return std::nullopt;
}

int Process::stop(std::chrono::milliseconds grace)
{
    if (pid_ <= 0) {
        return -1;
    }
    if (!status_) {
        ::kill(pid_, SIGTERM);
        if (!wait(grace)) {
            ::kill(pid_, SIGKILL);
            wait(5000ms);
        }
    }
    return status_.value_or(-1);
}

TempDir::TempDir()
{
    char pattern[] = "/tmp/activelight-itest-XXXXXX";
    path_ = ::mkdtemp(pattern);
}

TempDir::~TempDir()
{
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

// ------------------------------------------------------------------- Client --

Client::~Client() { close(); }

bool Client::connect(int port, std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
        if (!source_.empty()) {
            sockaddr_in local{};
            local.sin_family = AF_INET;
            if (::inet_pton(AF_INET, source_.c_str(), &local.sin_addr) != 1 ||
                ::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
                ::close(fd_);
                fd_ = -1;
                return false;
            }
        }
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        addr.sin_port = htons(static_cast<std::uint16_t>(port));
        if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
            int one = 1;
            ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            return true;
        }
        ::close(fd_);
        fd_ = -1;
        std::this_thread::sleep_for(50ms);
    }
    return false;
}

void Client::close()
{
    if (fd_ >= 0) {
        ::close(fd_);
        fd_ = -1;
    }
}

long Client::writeSome(const char* data, std::size_t size) { return ::send(fd_, data, size, MSG_NOSIGNAL); }

long Client::readSome(char* data, std::size_t size) { return ::recv(fd_, data, size, 0); }

bool Client::sendRaw(const std::string& bytes)
{
    std::size_t done = 0;
    while (fd_ >= 0 && done < bytes.size()) {
        const long n = writeSome(bytes.data() + done, bytes.size() - done);
        if (n <= 0) {
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    return fd_ >= 0;
}

bool Client::send(proto::Envelope envelope)
{
    envelope.set_sequence(++sequence_);
    std::string out;
    if (!net::appendEnvelope(out, envelope, net::kConsoleToAgentMaxPayload)) {
        return false;
    }
    return sendRaw(out);
}

std::optional<proto::Envelope> Client::receive(std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (true) {
        if (buffer_.size() >= net::kFrameHeaderBytes) {
            const auto* b = reinterpret_cast<const unsigned char*>(buffer_.data());
            const std::size_t len = (std::size_t{b[0]} << 24) | (std::size_t{b[1]} << 16) |
                                    (std::size_t{b[2]} << 8) | b[3];
            if (buffer_.size() >= net::kFrameHeaderBytes + len) {
                auto env = net::parseEnvelope(std::string_view(buffer_).substr(net::kFrameHeaderBytes, len));
                buffer_.erase(0, net::kFrameHeaderBytes + len);
                if (env) {
                    return *env;
                }
                continue;
            }
        }
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
        if (fd_ < 0 || left.count() <= 0) {
            return std::nullopt;
        }
        pollfd pfd{fd_, POLLIN, 0};
        if (!hasBufferedInput() && ::poll(&pfd, 1, static_cast<int>(left.count())) <= 0) {
            continue;
        }
        char chunk[65536];
        const long n = readSome(chunk, sizeof chunk);
        if (n <= 0) {
            peerClosed_ = true;
            close();
            return std::nullopt;
        }
        buffer_.append(chunk, static_cast<std::size_t>(n));
    }
}

std::optional<proto::Envelope> Client::receiveKind(proto::Envelope::MessageCase kind,
                                                   std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        auto env = receive(std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now()));
        if (!env) {
            return std::nullopt;
        }
        if (env->message_case() == kind) {
            return env;
        }
    }
    return std::nullopt;
}

bool Client::closedByPeer(std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!peerClosed_ && std::chrono::steady_clock::now() < until) {
        receive(50ms);
    }
    return peerClosed_;
}

std::optional<proto::Hello> Client::handshake(const std::string& operatorName, const std::string& key)
{
    auto hello = receiveKind(proto::Envelope::kHello, 10s);
    if (!hello) {
        return std::nullopt;
    }
    proto::Envelope mine;
    mine.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    mine.mutable_hello()->set_peer_name(operatorName);
    send(mine);
    if (!key.empty()) {
        proto::Envelope auth;
        auth.mutable_auth()->set_operator_name(operatorName);
        auth.mutable_auth()->set_hmac_sha256(net::hmacSha256(key, hello->hello().auth_nonce() + channelBinding()));
        send(auth);
        auto result = receiveKind(proto::Envelope::kAuthResult, 10s);
        if (!result || !result->auth_result().ok()) {
            return std::nullopt;
        }
    }
    return hello->hello();
}

bool Client::takeControl(bool force)
{
    proto::Envelope env;
    env.mutable_control_request()->set_take(true);
    env.mutable_control_request()->set_force(force);
    send(env);
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
        auto state = receiveKind(proto::Envelope::kControlState, 10s);
        if (!state) {
            return false;
        }
        if (state->control_state().you_control()) {
            return true;
        }
        if (!state->control_state().controller().empty()) {
            return false;  // someone else holds it
        }
    }
    return false;
}

bool Client::drive(double speed, double steering, bool deadman)
{
    proto::Envelope env;
    env.mutable_drive()->set_speed_mps(speed);
    env.mutable_drive()->set_steering_rad(steering);
    env.mutable_drive()->set_deadman_held(deadman);
    env.mutable_drive()->set_sequence(++driveSequence_);
    // Same machine as the agent: the clock offset is zero.
    env.mutable_drive()->set_sent_time_us(static_cast<std::uint64_t>(systemUs()) + driveTimeShiftUs_);
    return send(env);
}

// -------------------------------------------------------------- serial log --

std::vector<SerialEvent> readSerialLog(const std::string& path)
{
    std::vector<SerialEvent> events;
    std::istringstream in(readFile(path));
    std::string line;
    static const std::regex rx(R"(^(\d+) rx (\w+) seq=\d+ speed=([-0-9.e+]+))");
    static const std::regex wd(R"(^(\d+) watchdog)");
    std::smatch m;
    while (std::getline(in, line)) {
        if (std::regex_search(line, m, rx)) {
            if (line.find("ignored") != std::string::npos) {
                continue;
            }
            events.push_back({std::stoll(m[1]), m[2], std::stod(m[3])});
        } else if (std::regex_search(line, m, wd)) {
            events.push_back({std::stoll(m[1]), "watchdog", 0.0});
        }
    }
    return events;
}

std::optional<SerialEvent> firstZeroAfter(const std::vector<SerialEvent>& events, std::int64_t fromUs)
{
    for (const auto& e : events) {
        if (e.us >= fromUs && e.speed == 0.0) {
            return e;
        }
    }
    return std::nullopt;
}

std::optional<SerialEvent> lastMotion(const std::vector<SerialEvent>& events)
{
    std::optional<SerialEvent> last;
    for (const auto& e : events) {
        if (e.type == "drive" && e.speed != 0.0) {
            last = e;
        }
    }
    return last;
}

std::string agentBinary() { return ACTIVELIGHT_AGENT_BIN; }
std::string merlinSimBinary() { return ACTIVELIGHT_MERLIN_SIM_BIN; }

SerialRig::SerialRig(const TempDir& dir, std::vector<std::string> simArgs)
{
    agentEnd = dir.file("agent-tty");
    const std::string simEnd = dir.file("c167-tty");
    simLog = dir.file("merlin-sim.log");
    socat = std::make_unique<Process>(
        "socat",
        std::vector<std::string>{"socat", "pty,raw,echo=0,link=" + agentEnd, "pty,raw,echo=0,link=" + simEnd},
        dir.path());
    waitFor([&] { return std::filesystem::exists(agentEnd) && std::filesystem::exists(simEnd); }, 10s);
    std::vector<std::string> args{merlinSimBinary(), "--device", simEnd, "--log", simLog, "--quiet"};
    args.insert(args.end(), simArgs.begin(), simArgs.end());
    sim = std::make_unique<Process>("merlin-sim", args, dir.path());
    waitFor([&] { return readFile(simLog).find(" open ") != std::string::npos; }, 10s);
}

std::string testVideo()
{
    static std::once_flag once;
    static std::string path;
    std::call_once(once, [] {
        path = "/tmp/activelight-itest-video-" + std::to_string(::getpid()) + ".avi";
        // A dark, featureless scene with a moving grey bar: no laser pattern, so no
        // detector calibrates on it and detection never interferes with the
        // safety rules under test.
        const std::string cmd = "ffmpeg -nostdin -loglevel error -y -f lavfi -i "
                                "color=c=0x181818:size=320x240:rate=10 -vf "
                                "\"drawbox=x='mod(t*80,300)':y=100:w=20:h=40:color=0x303030:t=fill\" "
                                "-t 4 -c:v mjpeg -q:v 5 " + path;
        if (std::system(cmd.c_str()) != 0) {
            path.clear();
        }
        std::atexit([] { std::filesystem::remove(path); });
    });
    return path;
}

AgentProcess::AgentProcess(const TempDir& dir, const std::string& source, const std::string& serial,
                           const std::string& yaml, std::vector<std::string> extraArgs)
{
    const std::string config = dir.file("agent.yaml");
    std::ofstream(config) << yaml;
    std::vector<std::string> args{agentBinary(), "--config", config, "--source", source,
                                  "--listen", "127.0.0.1:0", "--serial", serial.empty() ? "none" : serial,
                                  "--log-level", "info"};
    if (yaml.find("operators") == std::string::npos) {
        args.emplace_back("--no-auth");
    }
    const bool tls = yaml.find("tls:") != std::string::npos ||
                     std::find(extraArgs.begin(), extraArgs.end(), "--tls-cert-dir") != extraArgs.end();
    if (!tls) {
        args.emplace_back("--insecure-plaintext");
    }
    args.insert(args.end(), extraArgs.begin(), extraArgs.end());
    process = std::make_unique<Process>("agent", args, dir.path());
    static const std::regex portLine(R"(listening on port (\d+))");
    static const std::regex fingerprintLine(R"(SHA-256 fingerprint ([0-9A-F:]{95}))");
    waitFor([&] {
        std::smatch m;
        const std::string err = process->stderrText();
        if (std::regex_search(err, m, portLine)) {
            port = std::stoi(m[1]);
            if (std::regex_search(err, m, fingerprintLine)) {
                fingerprint = m[1];
            }
            return true;
        }
        return !process->running();
    }, 20s);
}

bool onlyAwaitingCommand(const proto::Status& status)
{
    // Awaiting a fresh command, whatever stopped the rover first (a gap in the
    // commands, a trip of the C167's watchdog, the agent's own stall).
    if (status.drive().stop_reasons_size() != 1) {
        return false;
    }
    const auto r = status.drive().stop_reasons(0);
    return r == proto::STOP_REASON_AWAITING_COMMAND || r == proto::STOP_REASON_C167_WATCHDOG ||
           r == proto::STOP_REASON_AGENT_STALLED;
}

}  // namespace activelight::itest
