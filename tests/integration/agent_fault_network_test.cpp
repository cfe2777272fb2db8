// Fault injection on the console link, with the real agent and merlin-sim:
// a proxy that stalls, delays and drops the operator's frames; 1000
// connect/disconnect cycles and a slow-drip client; a captured control
// stream replayed; bit flips in Drive frames. Bounds are measured on
// merlin-sim's log against the times the proxy handed frames to the agent.
#include "fault_fixture.h"
#include "fault_proxy.h"

#include "activelight/net/framing.h"

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

const std::string kAuthYaml = operatorsYaml("alice");

using AgentFaultNetwork = AgentFaultTest;

// Latest element of the sorted `times` at or before `us`.
std::optional<std::int64_t> latestAtOrBefore(const std::vector<std::int64_t>& times, std::int64_t us)
{
    auto it = std::upper_bound(times.begin(), times.end(), us);
    if (it == times.begin()) {
        return std::nullopt;
    }
    return *std::prev(it);
}

// The rules "never drive on stale commands" checked on merlin-sim's log
// against the frames the proxy handed to the agent:
//  1. every motion follows a motion command the agent received within the
//     deadman (+ allowance): a stalled, delayed or lost stream stops the rover;
//  2. after motion stopped, motion resumes only after the agent received a
//     neutral command: held-back forward commands never restart it.
std::vector<std::string> staleCommandViolations(const std::vector<SerialEvent>& events,
                                                const std::vector<ForwardedFrame>& frames)
{
    std::vector<std::int64_t> live;
    std::vector<std::int64_t> neutral;
    for (const auto& f : frames) {
        if (!f.dropped && f.drive) {
            (f.deadman && f.speed != 0.0 ? live : neutral).push_back(f.us);
        }
    }
    std::vector<std::string> failures;
    std::optional<std::int64_t> lastMotionUs;
    bool stopped = false;
    for (const auto& e : events) {
        const bool motion = e.type == "drive" && e.speed != 0.0;
        if (!motion) {
            stopped = stopped || lastMotionUs.has_value();
            continue;
        }
        const auto command = latestAtOrBefore(live, e.us);
        if (!command || e.us - *command > kDeadmanUs + kSlackUs) {
            failures.push_back("motion at " + std::to_string(e.us) + " on a command " +
                               (command ? std::to_string((e.us - *command) / 1000) + " ms old" : "never sent"));
        }
        if (stopped) {
            const auto rearm = latestAtOrBefore(neutral, e.us);
            if (!rearm || *rearm < *lastMotionUs) {
                failures.push_back("motion at " + std::to_string(e.us) + " restarted without a fresh neutral command");
            }
        }
        stopped = false;
        lastMotionUs = e.us;
    }
    return failures;
}

std::optional<std::int64_t> lastLiveForwardedBefore(const std::vector<ForwardedFrame>& frames, std::int64_t us)
{
    std::optional<std::int64_t> last;
    for (const auto& f : frames) {
        if (!f.dropped && f.drive && f.deadman && f.speed != 0.0 && f.us < us) {
            last = f.us;
        }
    }
    return last;
}

TEST_F(AgentFaultNetwork, StalledDelayedOrLostDrivesNeverDriveOnStaleCommands)
{
    startRig();
    FaultProxy proxy(agent_->port);
    Client op;
    connectOperator(op, "", proxy.port());
    // Each fault starts while the rover moves; the operator holds forward
    // throughout and re-arms (neutral, then forward) only after the fault.
    const auto injectAndCheckStop = [&](const char* what, const std::function<void()>& fault, int periods,
                                        bool boundFromFaultStart) {
        ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << what << ": " << agentLog();
        drivePeriods(op, 0.5, 3);
        const std::int64_t from = systemUs();
        fault();
        drivePeriods(op, 0.5, periods);
        proxy.pass();
        drivePeriods(op, 0.5, 5);  // held-back commands arrive late (stall, delay)
        const auto last = lastLiveForwardedBefore(proxy.frames(), from);
        ASSERT_TRUE(last.has_value());
        const auto zero = firstZeroAfter(serial(), *last);
        ASSERT_TRUE(zero.has_value()) << what << ": the rover never stopped";
        if (boundFromFaultStart) {
            EXPECT_LE(zero->us - *last, kDeadmanUs + kSlackUs) << what;
            reportMeasured(std::string(what) + ": zero drive " + ms(zero->us - *last) +
                           " after the last command that reached the agent");
        }
        EXPECT_FALSE(firstMotionAfter(serial(), zero->us).has_value()) << what << ": drove on stale commands";
    };
    // Nothing reaches the agent for a second, then the held commands at once.
    injectAndCheckStop("stall", [&] { proxy.stall(); }, 10, true);
    // Every frame arrives twice the deadman late, in order.
    injectAndCheckStop("delay", [&] { proxy.delay(2 * std::chrono::milliseconds(kDeadmanUs / 1000)); }, 15, true);
    // Four frames in five lost (seeded: the same pattern every run, with runs
    // of lost frames longer than the deadman early on); the rover drives on
    // what gets through and stops at the first long gap (rule 1 below).
    injectAndCheckStop("loss", [&] { proxy.drop(0.8, 8); }, 30, false);
    // Healthy again: the same agent drives after a fresh command.
    ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << agentLog();
    for (const auto& failure : staleCommandViolations(serial(), proxy.frames())) {
        ADD_FAILURE() << failure;
    }
}

TEST_F(AgentFaultNetwork, AConstantNetworkDelayLongerThanTheDriveMaxAgeNeverDrives)
{
    // A steady 400 ms delay: the Drives arrive every 100 ms, so the deadman
    // (300 ms between arrivals) never trips, and even a proper re-arm
    // (neutral, then forward) would drive on commands 400 ms old. The age
    // check refuses them (server.drive_max_age_ms, default 200).
    startRig();
    FaultProxy proxy(agent_->port);
    Client op;
    connectOperator(op, "", proxy.port());
    ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << agentLog();
    proxy.delay(400ms);
    const std::int64_t from = systemUs();
    drivePeriods(op, 0.5, 10);
    op.drive(0.0, 0.0);  // a fresh neutral command, 400 ms late
    drivePeriods(op, 0.5, 20);
    const auto zero = firstZeroAfter(serial(), from);
    ASSERT_TRUE(zero.has_value()) << "the rover never stopped under the delay";
    EXPECT_FALSE(firstMotionAfter(serial(), zero->us).has_value()) << "drove on commands 400 ms old";
    std::optional<proto::Status> status;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        status = st;
        return st && st->server().drives_stale() > 0;
    }, 10s)) << agentLog();
    EXPECT_NE(agentLog().find("more than server.drive_max_age_ms 200"), std::string::npos) << agentLog();
    reportMeasured("constant 400 ms delay: zero " + ms(zero->us - from) + " after it began, " +
                   std::to_string(status->server().drives_stale()) + " stale Drives refused");
    // Without the delay the same session drives again after a fresh command.
    proxy.pass();
    drivePeriods(op, 0.5, 2);
    ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << agentLog();
}

TEST_F(AgentFaultNetwork, DrivesStampedWithAnOffClockAreRefused)
{
    startRig();
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << agentLog();
    // The console's clock offset estimate is a second off.
    const std::int64_t lastFresh = systemUs();
    op.setDriveTimeShift(-1'000'000);
    op.drive(0.0, 0.0);
    drivePeriods(op, 0.5, 10);
    const auto zero = firstZeroAfter(serial(), lastFresh);
    ASSERT_TRUE(zero.has_value());
    // The correctly stamped Drives sent before the shift stay valid until they
    // are server.drive_max_age_ms old; a starved agent (a loaded machine, a
    // sanitizer build) may still act on one of them after a stall stop. None
    // may move the rover after that.
    const std::int64_t freshUntil = std::max(zero->us, lastFresh + kDriveMaxAgeUs + kSlackUs);
    EXPECT_FALSE(firstMotionAfter(serial(), freshUntil).has_value()) << agentLog();
    op.setDriveTimeShift(1'000'000);
    op.drive(0.0, 0.0);
    drivePeriods(op, 0.5, 5);
    EXPECT_FALSE(firstMotionAfter(serial(), freshUntil).has_value()) << agentLog();
    op.setDriveTimeShift(0);
    ASSERT_TRUE(rearmAndDrive(op, 0.5).has_value()) << agentLog();
}

std::int64_t residentKb(int pid)
{
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) {
            return std::stoll(line.substr(6));
        }
    }
    return -1;
}

// One short-lived console of the churn; the kind rotates with `i`.
void churnOnce(int port, int i)
{
    Client c;
    if (!c.connect(port, 5s)) {
        ADD_FAILURE() << "connection " << i << " refused";
        return;
    }
    if (i % 10 == 9) {
        return;  // gone before reading the agent's Hello
    }
    if (i % 10 == 5) {
        EXPECT_TRUE(c.handshake("churn").has_value()) << "connection " << i;
        EXPECT_TRUE(c.receiveKind(M::kControlState, 5s).has_value()) << "connection " << i;
        return;
    }
    EXPECT_TRUE(c.receiveKind(M::kHello, 5s).has_value()) << "connection " << i;
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    hello.mutable_hello()->set_peer_name("churn");
    if (i % 10 == 3) {
        c.send(hello);  // Hello, then vanish
    } else if (i % 10 == 7) {
        hello.set_sequence(1);
        std::string frame;
        ASSERT_TRUE(net::appendEnvelope(frame, hello, net::kConsoleToAgentMaxPayload));
        c.sendRaw(frame.substr(0, frame.size() / 2));  // half a frame, then vanish
    }
}

TEST_F(AgentFaultNetwork, ConnectionChurnAndSlowDripLeaveMemoryAndOtherConsolesAlone)
{
    agent_ = std::make_unique<AgentProcess>(dir_, testVideo(), "", faultConfig());
    ASSERT_GT(agent_->port, 0) << agentLog();
    const int pid = agent_->process->pid();

    // A well-behaved console that only watches, for the whole test.
    Client watcher;
    ASSERT_TRUE(watcher.connect(agent_->port));
    ASSERT_TRUE(watcher.handshake("watcher").has_value());
    std::atomic<bool> done{false};
    std::mutex mutex;  // guards the three below (watcher thread writes, test reads after join)
    std::vector<std::int64_t> bundleUs;
    std::vector<std::int64_t> statusUs;
    bool watcherClosed = false;
    std::thread watch([&] {
        while (!done) {
            auto env = watcher.receive(200ms);
            std::lock_guard lock(mutex);
            if (env && env->has_frame_bundle()) {
                bundleUs.push_back(static_cast<std::int64_t>(env->frame_bundle().sent_time_us()));
            } else if (env && env->has_status()) {
                statusUs.push_back(static_cast<std::int64_t>(env->status().agent_time_us()));
            } else if (watcher.closedByPeer(0ms)) {
                watcherClosed = true;
                return;
            }
        }
    });
    ASSERT_TRUE(waitFor([&] {
        std::lock_guard lock(mutex);
        return bundleUs.size() >= 3;
    }, 20s)) << agentLog();

    // A slow-drip client: after its Hello, one byte of a 200-byte frame every 200 ms.
    std::atomic<int> dripped{0};
    std::atomic<bool> dripClosed{false};
    std::thread drip([&] {
        Client c;
        if (!c.connect(agent_->port) || !c.handshake("drip")) {
            return;
        }
        std::string frame("\x00\x00\x00\xC8", 4);
        frame += std::string(200, '\x01');
        for (std::size_t i = 0; i < frame.size() && !done; ++i) {
            if (!c.sendRaw(frame.substr(i, 1)) || c.closedByPeer(200ms)) {
                dripClosed = true;
                return;
            }
            ++dripped;
        }
    });

    std::vector<std::int64_t> rss;
    for (int i = 0; i < 1000; ++i) {
        churnOnce(agent_->port, i);
        if (i % 100 == 99) {
            rss.push_back(residentKb(pid));
        }
    }
    drip.join();
    done = true;
    watch.join();

    // Memory: after a warm-up of 200 connections, stable within a few MB.
    ASSERT_EQ(rss.size(), 10U);
    std::string trace;
    for (auto kb : rss) {
        trace += std::to_string(kb) + " ";
    }
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    // AddressSanitizer keeps freed memory in its quarantine (up to 256 MB), so
    // resident memory grows with every connection's buffers there; the leak
    // check of that build covers what this bound covers elsewhere.
    // ThreadSanitizer maps shadow and history memory for every address the
    // connections touch (8 MB over 800 connections there), so the bound is
    // asserted only in builds without either.
    constexpr bool kRssIsMeaningful = false;
#else
    constexpr bool kRssIsMeaningful = true;
#endif
    if (kRssIsMeaningful) {
        EXPECT_LE(rss.back() - rss[1], 4 * 1024) << "VmRSS (kB) every 100 connections: " << trace;
    }
    reportMeasured("1000 connections: VmRSS (kB) every 100: " + trace + "(growth after 200: " +
                   std::to_string(rss.back() - rss[1]) + " kB)");
    // The slow drip was cut off by the partial-message timeout, long before
    // its frame could have completed.
    EXPECT_TRUE(dripClosed.load());
    EXPECT_LT(dripped.load(), 200);
    EXPECT_NE(agentLog().find("no complete message within the timeout"), std::string::npos);
    // The watcher kept receiving bundles and status throughout (agent's own stamps).
    EXPECT_FALSE(watcherClosed);
    const auto maxGap = [](const std::vector<std::int64_t>& t) {
        std::int64_t gap = 0;
        for (std::size_t i = 1; i < t.size(); ++i) {
            gap = std::max(gap, t[i] - t[i - 1]);
        }
        return gap;
    };
    EXPECT_GE(statusUs.size(), 2U);
    EXPECT_LE(maxGap(bundleUs), 2'000'000) << bundleUs.size() << " bundles";
    EXPECT_LE(maxGap(statusUs), 3'000'000) << statusUs.size() << " status messages";
    reportMeasured("slow drip closed after " + std::to_string(dripped.load()) + " of 204 bytes; watcher: " +
                   std::to_string(bundleUs.size()) + " bundles (largest gap " + ms(maxGap(bundleUs)) + "), " +
                   std::to_string(statusUs.size()) + " status (largest gap " + ms(maxGap(statusUs)) + ")");
    EXPECT_TRUE(agent_->process->running());
}

std::vector<std::string> splitFrames(const std::string& bytes)
{
    std::vector<std::string> frames;
    std::size_t pos = 0;
    while (pos + net::kFrameHeaderBytes <= bytes.size()) {
        const auto* b = reinterpret_cast<const unsigned char*>(bytes.data() + pos);
        const std::size_t len = (std::size_t{b[0]} << 24) | (std::size_t{b[1]} << 16) | (std::size_t{b[2]} << 8) | b[3];
        if (pos + net::kFrameHeaderBytes + len > bytes.size()) {
            break;
        }
        frames.push_back(bytes.substr(pos, net::kFrameHeaderBytes + len));
        pos += net::kFrameHeaderBytes + len;
    }
    return frames;
}

// Reads until the Pong answering `probe`; returns the Rejects seen before it.
std::vector<proto::Reject> rejectsUntilPong(Client& c, std::uint64_t probe)
{
    std::vector<proto::Reject> rejects;
    proto::Envelope ping;
    ping.mutable_ping()->set_console_time_us(probe);
    c.send(ping);
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
        auto env = c.receive(1s);
        if (env && env->has_reject()) {
            rejects.push_back(env->reject());
        } else if (env && env->has_pong() && env->pong().console_time_us() == probe) {
            return rejects;
        } else if (c.closedByPeer(0ms)) {
            break;
        }
    }
    ADD_FAILURE() << "no Pong for probe " << probe;
    return rejects;
}

TEST_F(AgentFaultNetwork, ReplayedControlStreamIsRejected)
{
    startRig("", kAuthYaml);
    // The operator's session, captured byte for byte on the way.
    FaultProxy proxy(agent_->port);
    Client a;
    ASSERT_TRUE(a.connect(proxy.port()));
    const auto helloA = a.handshake("alice", kKeyBytes);
    ASSERT_TRUE(helloA.has_value()) << agentLog();
    ASSERT_TRUE(a.takeControl());
    ASSERT_TRUE(waitFor([&] {
        auto st = a.receiveKind(M::kStatus, 200ms);
        return st && st->status().merlin_link() == proto::LINK_STATE_UP &&
               st->status().camera().state() == proto::LINK_STATE_UP;
    }, 20s)) << agentLog();
    ASSERT_TRUE(rearmAndDrive(a, 0.5).has_value()) << agentLog();
    drivePeriods(a, 0.5, 3);
    const std::int64_t closed = systemUs();
    a.close();
    ASSERT_TRUE(waitFor([&] { return firstZeroAfter(serial(), closed).has_value(); }, 5s));
    const std::string captured = proxy.consoleBytes();
    const auto frames = splitFrames(captured);
    ASSERT_GT(frames.size(), 5U);

    // The whole stream on a new connection: the Auth answers the old nonce.
    const std::int64_t replayed = systemUs();
    Client b;
    ASSERT_TRUE(b.connect(agent_->port));
    auto helloB = b.receiveKind(M::kHello, 5s);
    ASSERT_TRUE(helloB.has_value());
    EXPECT_NE(helloB->hello().auth_nonce(), helloA->auth_nonce());
    b.sendRaw(captured);
    auto result = b.receiveKind(M::kAuthResult, 5s);
    ASSERT_TRUE(result.has_value());
    EXPECT_FALSE(result->auth_result().ok());
    EXPECT_TRUE(b.closedByPeer(5s));
    EXPECT_NE(agentLog().find("authentication failed"), std::string::npos);

    // The captured frames injected into a live, authenticated, armed session:
    // their sequence numbers are behind, so every one is rejected and counted.
    Client c;
    ASSERT_TRUE(c.connect(agent_->port));
    ASSERT_TRUE(c.handshake("alice", kKeyBytes).has_value());
    ASSERT_TRUE(c.takeControl());
    c.setSequence(1'000'000);
    c.drive(0.0, 0.0);  // armed: an accepted forward Drive would move the rover
    const std::int64_t injected = systemUs();
    c.sendRaw(captured);
    const auto rejects = rejectsUntilPong(c, 77);
    EXPECT_EQ(rejects.size(), frames.size());
    reportMeasured("replay into a live session: " + std::to_string(rejects.size()) + " of " +
                   std::to_string(frames.size()) + " frames rejected");
    for (const auto& r : rejects) {
        EXPECT_NE(r.reason().find("sequence"), std::string::npos) << r.reason();
    }
    EXPECT_FALSE(waitFor([&] { return firstMotionAfter(serial(), replayed).has_value(); }, 500ms))
        << "a replayed command reached the C167";
    auto st = c.receiveKind(M::kStatus, 5s);
    ASSERT_TRUE(st.has_value());
    EXPECT_GE(st->status().messages_rejected(), rejects.size());
    // The session itself is fine: its own fresh commands drive.
    const auto rearmed = rearmAndDrive(c, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), injected)->us, *rearmed);
}

std::uint64_t readVarint(const std::string& p, std::size_t& pos, std::vector<std::size_t>* mark)
{
    std::uint64_t v = 0;
    for (int shift = 0; pos < p.size() && shift < 64; shift += 7) {
        if (mark != nullptr) {
            mark->push_back(pos);
        }
        const auto byte = static_cast<unsigned char>(p[pos++]);
        v |= std::uint64_t{byte & 0x7FU} << shift;
        if ((byte & 0x80U) == 0) {
            break;
        }
    }
    return v;
}

// Offsets of the protobuf keys and length prefixes in [pos, end) of `p`,
// descending into the Drive: the bytes that carry structure, not values.
void structuralBytes(const std::string& p, std::size_t pos, std::size_t end, std::vector<std::size_t>& out)
{
    while (pos < end) {
        const std::uint64_t key = readVarint(p, pos, &out);
        switch (key & 7U) {
            case 0:
                readVarint(p, pos, nullptr);
                break;
            case 1:
                pos += 8;
                break;
            case 5:
                pos += 4;
                break;
            case 2: {
                const std::uint64_t len = readVarint(p, pos, &out);
                if ((key >> 3) == proto::Envelope::kDriveFieldNumber) {
                    structuralBytes(p, pos, pos + len, out);
                }
                pos += len;
                break;
            }
            default:
                return;
        }
    }
}

TEST_F(AgentFaultNetwork, BitFlippedDriveFramesAreRejected)
{
    startRig();
    Client op;
    connectOperator(op);
    std::uint64_t driveSequence = 0;
    const auto driveEnvelope = [&](double speed) {
        proto::Envelope env;
        env.set_sequence(op.nextSequence());
        op.setSequence(env.sequence());
        env.mutable_drive()->set_speed_mps(speed);
        env.mutable_drive()->set_deadman_held(true);
        env.mutable_drive()->set_sequence(++driveSequence);
        env.mutable_drive()->set_sent_time_us(static_cast<std::uint64_t>(systemUs()));
        return env;
    };
    const auto sendDrive = [&](double speed) {
        std::string frame;
        EXPECT_TRUE(net::appendEnvelope(frame, driveEnvelope(speed), net::kConsoleToAgentMaxPayload));
        op.sendRaw(frame);
    };
    // Control: the same frames unflipped do drive.
    sendDrive(0.0);
    ASSERT_TRUE(waitFor([&] {
        sendDrive(0.5);
        op.receive(100ms);
        return lastMotion(serial()).has_value();
    }, 10s)) << agentLog();
    sendDrive(0.0);
    std::optional<SerialEvent> stopped;
    ASSERT_TRUE(waitFor([&] {
        stopped = firstZeroAfter(serial(), lastMotion(serial())->us + 1);
        return stopped.has_value();
    }, 5s));
    const std::int64_t from = stopped->us;
    int flips = 0;
    std::size_t rejected = 0;
    for (int round = 0; round < 64; ++round) {
        // Each flipped frame follows a neutral command, so the supervisor is
        // armed: had the agent taken it as Drive(0.5), the rover would move.
        sendDrive(0.0);
        const proto::Envelope env = driveEnvelope(0.5);
        const std::string payload = env.SerializeAsString();
        std::vector<std::size_t> structure;
        structuralBytes(payload, 0, payload.size(), structure);
        if (static_cast<std::size_t>(round / 8) >= structure.size()) {
            break;
        }
        std::string flipped = payload;
        flipped[structure[round / 8]] = static_cast<char>(flipped[structure[round / 8]] ^ (1 << (round % 8)));
        // Judged by the same parser the agent uses: a single flip in a key or
        // length never yields another motion command (one that lost its
        // sent_time_us is refused by the agent as untimed).
        const auto decoded = net::parseEnvelope(flipped);
        const bool motion = decoded && decoded->has_drive() && decoded->drive().deadman_held() &&
                            decoded->drive().speed_mps() != 0.0 && decoded->sequence() == env.sequence() &&
                            decoded->drive().sequence() == env.drive().sequence() &&
                            decoded->drive().sent_time_us() == env.drive().sent_time_us();
        EXPECT_FALSE(motion) << "flip of bit " << round % 8 << " of byte " << structure[round / 8]
                             << " still decodes as a motion command";
        std::string frame;
        ASSERT_TRUE(net::appendFrame(frame, flipped, net::kConsoleToAgentMaxPayload));
        op.sendRaw(frame);
        const auto rejects = rejectsUntilPong(op, 1000 + static_cast<std::uint64_t>(round));
        ++flips;
        rejected += rejects.size();
        if (!decoded) {
            EXPECT_EQ(rejects.size(), 1U) << "unparsable flip of byte " << structure[round / 8] << " not rejected";
        }
    }
    sendDrive(0.0);
    EXPECT_GT(flips, 40);
    // Most flips of the structure make the message unparsable or out of
    // sequence; the rest decode to messages that cannot move the rover
    // (Stop, a neutral or deadman-released Drive).
    EXPECT_GT(rejected, static_cast<std::size_t>(flips) * 3 / 4) << rejected << " of " << flips << " rejected";
    EXPECT_FALSE(waitFor([&] { return firstMotionAfter(serial(), from).has_value(); }, 300ms))
        << "a bit-flipped frame moved the rover";
    auto st = op.receiveKind(M::kStatus, 5s);
    ASSERT_TRUE(st.has_value());
    EXPECT_GE(st->status().messages_rejected(), rejected);
    reportMeasured(std::to_string(flips) + " flips of key/length bytes, " + std::to_string(rejected) +
                   " rejected, none moved the rover");
}

}  // namespace
}  // namespace activelight::itest
