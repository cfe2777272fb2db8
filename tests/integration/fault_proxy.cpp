// Implementation of the fault-injecting loopback TCP proxy.
#include "fault_proxy.h"

#include "process_fixture.h"

#include "activelight/net/framing.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <limits>

namespace activelight::itest {

namespace {

// Anything announcing more than this is not a console frame: pass it on raw.
constexpr std::size_t kMaxFrame = 1024 * 1024;

std::int64_t steadyUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

bool sendAll(int fd, const std::string& data)
{
    std::size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::send(fd, data.data() + done, data.size() - done, MSG_NOSIGNAL);
        if (n <= 0) {
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    return true;
}

int connectLoopback(int port)
{
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        ::close(fd);
        return -1;
    }
    int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return fd;
}

}  // namespace

FaultProxy::FaultProxy(int agentPort, bool framed) : agentPort_(agentPort), framed_(framed)
{
    listenFd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(listenFd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    ::bind(listenFd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    ::listen(listenFd_, 4);
    socklen_t len = sizeof addr;
    ::getsockname(listenFd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    int fds[2];
    if (::pipe2(fds, O_NONBLOCK | O_CLOEXEC) == 0) {
        wakeRead_ = fds[0];
        wakeWrite_ = fds[1];
    }
    thread_ = std::thread([this] { run(); });
}

FaultProxy::~FaultProxy()
{
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    (void)!::write(wakeWrite_, "x", 1);
    thread_.join();
    ::close(listenFd_);
    ::close(wakeRead_);
    ::close(wakeWrite_);
}

void FaultProxy::pass()
{
    {
        std::lock_guard lock(mutex_);
        mode_ = Mode::Pass;
        const std::int64_t now = steadyUs();
        for (auto& p : pending_) {
            p.releaseUs = std::min(p.releaseUs, now);
        }
    }
    (void)!::write(wakeWrite_, "x", 1);
}

void FaultProxy::delay(std::chrono::milliseconds d)
{
    {
        std::lock_guard lock(mutex_);
        mode_ = Mode::Delay;
        delayUs_ = static_cast<std::int64_t>(d.count()) * 1000;
        const std::int64_t now = steadyUs();
        for (auto& p : pending_) {
            p.releaseUs = std::min(p.releaseUs, now);
        }
    }
    (void)!::write(wakeWrite_, "x", 1);
}

void FaultProxy::stall()
{
    std::lock_guard lock(mutex_);
    mode_ = Mode::Stall;
}

void FaultProxy::drop(double probability, unsigned seed)
{
    std::lock_guard lock(mutex_);
    mode_ = Mode::Drop;
    dropProbability_ = probability;
    rng_.seed(seed);
}

void FaultProxy::flipNext(std::size_t index, int bit)
{
    std::lock_guard lock(mutex_);
    flip_ = std::make_pair(index, bit);
}

bool FaultProxy::flipPending() const
{
    std::lock_guard lock(mutex_);
    return flip_.has_value();
}

std::vector<ForwardedFrame> FaultProxy::frames() const
{
    std::lock_guard lock(mutex_);
    return frames_;
}

std::string FaultProxy::consoleBytes() const
{
    std::lock_guard lock(mutex_);
    return consoleBytes_;
}

void FaultProxy::clearRecords()
{
    std::lock_guard lock(mutex_);
    frames_.clear();
    consoleBytes_.clear();
}

void FaultProxy::run()
{
    while (true) {
        {
            std::lock_guard lock(mutex_);
            if (stop_) {
                return;
            }
        }
        pollfd fds[2] = {{listenFd_, POLLIN, 0}, {wakeRead_, POLLIN, 0}};
        ::poll(fds, 2, 200);
        if ((fds[1].revents & POLLIN) != 0) {
            char drain[64];
            while (::read(wakeRead_, drain, sizeof drain) > 0) {
            }
        }
        if ((fds[0].revents & POLLIN) != 0) {
            const int client = ::accept(listenFd_, nullptr, nullptr);
            if (client >= 0) {
                int one = 1;
                ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                serve(client);
                ::close(client);
            }
        }
    }
}

// Relays one console until either side closes or the proxy stops.
void FaultProxy::serve(int client)
{
    const int upstream = connectLoopback(agentPort_);
    if (upstream < 0) {
        return;
    }
    std::string fromConsole;
    std::string fromAgent;
    while (true) {
        {
            std::lock_guard lock(mutex_);
            if (stop_) {
                break;
            }
        }
        pollfd fds[3] = {{client, POLLIN, 0}, {upstream, POLLIN, 0}, {wakeRead_, POLLIN, 0}};
        ::poll(fds, 3, pollTimeoutMs());
        if ((fds[2].revents & POLLIN) != 0) {
            char drain[64];
            while (::read(wakeRead_, drain, sizeof drain) > 0) {
            }
        }
        if ((fds[0].revents & (POLLIN | POLLHUP | POLLERR)) != 0 && !pump(client, upstream, fromConsole, true)) {
            break;
        }
        if ((fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0 && !pump(upstream, client, fromAgent, false)) {
            break;
        }
        if (!releaseDue(upstream)) {
            break;
        }
    }
    std::lock_guard lock(mutex_);
    pending_.clear();  // the console is gone: what it sent dies with it
    ::close(upstream);
}

// Reads what `from` has; upstream data is cut into frames and queued, the
// agent's data goes straight to the console. False when `from` closed.
bool FaultProxy::pump(int from, int to, std::string& buffer, bool upstream)
{
    char chunk[16 * 1024];
    const ssize_t n = ::recv(from, chunk, sizeof chunk, 0);
    if (n <= 0) {
        return false;
    }
    if (!upstream) {
        return sendAll(to, std::string(chunk, static_cast<std::size_t>(n)));
    }
    {
        std::lock_guard lock(mutex_);
        consoleBytes_.append(chunk, static_cast<std::size_t>(n));
        if (flip_ && flip_->first < static_cast<std::size_t>(n)) {
            chunk[flip_->first] = static_cast<char>(chunk[flip_->first] ^ (1 << flip_->second));
            flip_.reset();
        }
    }
    buffer.append(chunk, static_cast<std::size_t>(n));
    queueFrames(buffer);
    return true;
}

void FaultProxy::queueFrames(std::string& buffer)
{
    std::lock_guard lock(mutex_);
    while (buffer.size() >= net::kFrameHeaderBytes) {
        const auto* b = reinterpret_cast<const unsigned char*>(buffer.data());
        const std::size_t len = (std::size_t{b[0]} << 24) | (std::size_t{b[1]} << 16) |
                                (std::size_t{b[2]} << 8) | b[3];
        std::size_t take = net::kFrameHeaderBytes + len;
        if (!framed_ || len > kMaxFrame) {
            take = buffer.size();  // not a frame: hand the bytes on as they are
        } else if (buffer.size() < take) {
            return;
        }
        std::string frame = buffer.substr(0, take);
        buffer.erase(0, take);
        const std::int64_t now = steadyUs();
        switch (mode_) {
            case Mode::Pass:
                pending_.push_back({now, std::move(frame)});
                break;
            case Mode::Delay:
                pending_.push_back({now + delayUs_, std::move(frame)});
                break;
            case Mode::Stall:
                pending_.push_back({std::numeric_limits<std::int64_t>::max(), std::move(frame)});
                break;
            case Mode::Drop:
                if (std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < dropProbability_) {
                    record(frame, true);
                } else {
                    pending_.push_back({now, std::move(frame)});
                }
                break;
        }
    }
}

// Hands on every frame whose time has come, in arrival order.
bool FaultProxy::releaseDue(int upstream)
{
    std::lock_guard lock(mutex_);
    const std::int64_t now = steadyUs();
    while (!pending_.empty() && pending_.front().releaseUs <= now) {
        if (!sendAll(upstream, pending_.front().frame)) {
            return false;
        }
        record(pending_.front().frame, false);
        pending_.pop_front();
    }
    return true;
}

int FaultProxy::pollTimeoutMs() const
{
    std::lock_guard lock(mutex_);
    if (pending_.empty() || pending_.front().releaseUs == std::numeric_limits<std::int64_t>::max()) {
        return 50;
    }
    const std::int64_t waitUs = pending_.front().releaseUs - steadyUs();
    return static_cast<int>(std::clamp<std::int64_t>((waitUs + 999) / 1000, 0, 50));
}

// Caller holds mutex_.
void FaultProxy::record(const std::string& frame, bool dropped)
{
    ForwardedFrame f;
    f.us = systemUs();
    f.dropped = dropped;
    if (frame.size() > net::kFrameHeaderBytes) {
        auto env = net::parseEnvelope(std::string_view(frame).substr(net::kFrameHeaderBytes));
        if (env && env->has_drive()) {
            f.drive = true;
            f.speed = env->drive().speed_mps();
            f.deadman = env->drive().deadman_held();
        }
    }
    frames_.push_back(f);
}

}  // namespace activelight::itest
