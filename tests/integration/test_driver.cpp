// activelight-test-driver: a minimal operator console for the fault tests. It
// connects to the agent, authenticates, takes control and sends Drive at a
// fixed rate until it is killed or the agent closes the connection.
#include "process_fixture.h"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <string>

namespace {

using namespace std::chrono_literals;

// "00ff.." -> raw bytes; empty on a malformed string.
std::string fromHex(const std::string& hex)
{
    if (hex.size() % 2 != 0) {
        return {};
    }
    std::string out;
    for (std::size_t i = 0; i < hex.size(); i += 2) {
        const int hi = std::stoi(hex.substr(i, 1), nullptr, 16);
        const int lo = std::stoi(hex.substr(i + 1, 1), nullptr, 16);
        out.push_back(static_cast<char>(hi * 16 + lo));
    }
    return out;
}

}  // namespace

int main(int argc, char** argv)
{
    CLI::App app{"activelight-test-driver: connects to an agent, takes control and drives at a fixed rate"};
    int port = 0;
    std::string operatorName = "test-driver";
    std::string keyHex;
    double speed = 0.5;
    double steering = 0.0;
    double rateHz = 10.0;
    bool force = false;
    app.add_option("--port,-p", port, "agent port on 127.0.0.1")->required()->check(CLI::Range(1, 65535));
    app.add_option("--operator", operatorName, "operator name");
    app.add_option("--key", keyHex, "operator key (hex) when the agent requires authentication")
        ->check([](const std::string& s) {
            return s.size() % 2 == 0 && s.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos
                       ? std::string()
                       : std::string("must be an even number of hex digits");
        });
    app.add_option("--speed", speed, "commanded speed, m/s")->check(CLI::Range(-5.0, 5.0));
    app.add_option("--steering", steering, "commanded steering, rad")->check(CLI::Range(-1.0, 1.0));
    app.add_option("--rate-hz", rateHz, "drive commands per second")->check(CLI::Range(1.0, 100.0));
    app.add_flag("--force", force, "take control over from another console");
    CLI11_PARSE(app, argc, argv);

    activelight::itest::Client client;
    if (!client.connect(port)) {
        std::fprintf(stderr, "activelight-test-driver: cannot connect to 127.0.0.1:%d\n", port);
        return 1;
    }
    if (!client.handshake(operatorName, fromHex(keyHex))) {
        std::fprintf(stderr, "activelight-test-driver: handshake failed\n");
        return 1;
    }
    if (!client.takeControl(force)) {
        std::fprintf(stderr, "activelight-test-driver: could not take control\n");
        return 1;
    }
    client.drive(0.0, 0.0);  // neutral arms the supervisor
    std::printf("driving speed=%g steering=%g\n", speed, steering);
    std::fflush(stdout);
    const auto period = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / rateHz));
    auto next = std::chrono::steady_clock::now();
    while (true) {
        if (!client.drive(speed, steering)) {
            std::fprintf(stderr, "activelight-test-driver: connection lost\n");
            return 1;
        }
        next += period;
        // Read (and discard) what the agent sends until the next command is due.
        while (std::chrono::steady_clock::now() < next) {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next - std::chrono::steady_clock::now());
            client.receive(std::max(left, 1ms));
            if (client.closedByPeer(0ms)) {
                std::fprintf(stderr, "activelight-test-driver: the agent closed the connection\n");
                return 1;
            }
        }
    }
}
