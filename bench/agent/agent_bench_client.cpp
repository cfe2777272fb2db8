// Console-side measurement client for bench/agent/run_agent_bench.sh:
// connects to an agent, receives frame bundles for a while and prints the
// bundle rate, skipped frames, the agent's own capture-to-send median, the
// capture-to-receive latency (same host, same clock) and the medians of the
// agent's stage timings (slot wait, decode, detect, encode).
#include "activelight/net/framing.h"
#include "activelight.pb.h"

#include <CLI/CLI.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace {

std::int64_t systemUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

double percentile(std::vector<double> v, double p)
{
    if (v.empty()) {
        return 0.0;
    }
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

int connectTo(int port)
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

void sendEnvelope(int fd, activelight::proto::Envelope env, std::uint64_t& seq)
{
    env.set_sequence(++seq);
    std::string out;
    (void)activelight::net::appendEnvelope(out, env, activelight::net::kConsoleToAgentMaxPayload);
    (void)::send(fd, out.data(), out.size(), MSG_NOSIGNAL);
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"activelight-agent-bench-client: measures what a console receives from an agent"};
    int port = 7400;
    double seconds = 20.0;
    double warmup = 3.0;
    app.add_option("--port", port, "agent port on 127.0.0.1")->check(CLI::Range(1, 65535));
    app.add_option("--seconds", seconds, "measurement time")->check(CLI::Range(1.0, 3600.0));
    app.add_option("--warmup", warmup, "seconds ignored first (calibration)")->check(CLI::Range(0.0, 600.0));
    CLI11_PARSE(app, argc, argv);

    int fd = -1;
    for (int i = 0; i < 100 && fd < 0; ++i) {
        fd = connectTo(port);
        if (fd < 0) {
            ::usleep(100000);
        }
    }
    if (fd < 0) {
        std::fprintf(stderr, "bench-client: cannot connect to 127.0.0.1:%d\n", port);
        return 1;
    }
    std::uint64_t seq = 0;
    activelight::proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(activelight::proto::PROTOCOL_VERSION_CURRENT);
    hello.mutable_hello()->set_peer_name("bench-client");
    sendEnvelope(fd, hello, seq);

    activelight::net::FrameDecoder decoder(activelight::net::kAgentToConsoleMaxPayload);
    const std::int64_t start = systemUs();
    const std::int64_t measureFrom = start + static_cast<std::int64_t>(warmup * 1e6);
    const std::int64_t end = measureFrom + static_cast<std::int64_t>(seconds * 1e6);
    std::vector<double> latencyMs;
    std::vector<double> agentSendMs;
    std::vector<double> agentCpu;
    // The agent's own stage timings per bundle: where its CPU goes.
    std::vector<double> waitMs, decodeMs, detectMs, encodeMs;
    std::uint64_t bundles = 0;
    std::uint64_t skipped = 0;
    std::uint64_t dropped0 = 0;
    std::uint64_t dropped1 = 0;
    bool haveDropped0 = false;
    std::vector<char> buf(1 << 16);
    while (systemUs() < end) {
        pollfd pfd{fd, POLLIN, 0};
        if (::poll(&pfd, 1, 200) <= 0) {
            continue;
        }
        const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
        if (n <= 0 || !decoder.feed(buf.data(), static_cast<std::size_t>(n))) {
            std::fprintf(stderr, "bench-client: connection lost\n");
            return 1;
        }
        while (auto payload = decoder.next()) {
            auto env = activelight::net::parseEnvelope(*payload);
            const std::int64_t now = systemUs();
            if (!env || now < measureFrom) {
                continue;
            }
            if (env->has_frame_bundle()) {
                ++bundles;
                skipped += env->frame_bundle().frames_skipped();
                latencyMs.push_back(static_cast<double>(now - static_cast<std::int64_t>(env->frame_bundle().capture_time_us())) / 1000.0);
                const auto& t = env->frame_bundle().timings();
                waitMs.push_back(t.capture_ms());
                decodeMs.push_back(t.decode_ms());
                detectMs.push_back(t.detect_ms());
                encodeMs.push_back(t.encode_ms());
            } else if (env->has_status()) {
                const auto& st = env->status();
                if (st.capture_to_send_ms_median() > 0.0) {
                    agentSendMs.push_back(st.capture_to_send_ms_median());
                }
                agentCpu.push_back(st.cpu_percent());
                if (!haveDropped0) {
                    dropped0 = st.camera().frames_dropped();
                    haveDropped0 = true;
                }
                dropped1 = st.camera().frames_dropped();
            }
        }
    }
    std::printf("bundles=%llu rate_hz=%.2f frames_skipped=%llu slot_drops=%llu "
                "capture_to_receive_ms_median=%.2f p99=%.2f agent_capture_to_send_ms_median=%.2f "
                "agent_reported_cpu_percent_median=%.2f stage_median_ms(wait/decode/detect/encode)=%.2f/%.2f/%.2f/%.2f\n",
                static_cast<unsigned long long>(bundles), static_cast<double>(bundles) / seconds,
                static_cast<unsigned long long>(skipped), static_cast<unsigned long long>(dropped1 - dropped0),
                percentile(latencyMs, 0.5), percentile(latencyMs, 0.99), percentile(agentSendMs, 0.5),
                percentile(agentCpu, 0.5), percentile(waitMs, 0.5), percentile(decodeMs, 0.5),
                percentile(detectMs, 0.5), percentile(encodeMs, 0.5));
    ::close(fd);
    return 0;
}
