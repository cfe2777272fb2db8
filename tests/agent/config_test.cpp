// Tests of configuration parsing and validation.
#include "activelight/agent/config.h"

#include <gtest/gtest.h>

namespace activelight::agent {
namespace {

const char* kValid = R"(
rover_name: merlin-2
camera:
  source: http://192.168.0.90/axis-cgi/mjpg/video.cgi
  resolution: 640x480
  fps: 30
server:
  listen: 0.0.0.0:7401
  auth: hmac
  operators:
    - {name: alice, key: 00112233445566778899aabbccddeeff}
merlin:
  device: /dev/ttyS0
  baud: 57600
safety:
  deadman_ms: 250
)";

TEST(AgentConfig, ParsesAValidFile)
{
    auto config = parseConfig(kValid, "test.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->roverName, "merlin-2");
    EXPECT_EQ(config->camera.width, 640);
    EXPECT_EQ(config->camera.height, 480);
    EXPECT_DOUBLE_EQ(config->camera.fps, 30.0);
    EXPECT_EQ(config->server.listenHost, "0.0.0.0");
    EXPECT_EQ(config->server.listenPort, 7401);
    ASSERT_EQ(config->server.operators.size(), 1U);
    EXPECT_EQ(config->server.operators[0].key.size(), 16U);
    EXPECT_EQ(config->merlin.baud, 57600);
    EXPECT_EQ(config->safety.deadmanMs, 250);
}

TEST(AgentConfig, ParsesJson)
{
    auto config = parseConfig(R"({"server": {"auth": "none", "listen": "127.0.0.1:0"},
                                  "detector": {"name": "camshift"}})", "x.json");
    ASSERT_TRUE(config) << config.error();
    EXPECT_FALSE(config->server.authRequired);
    EXPECT_EQ(config->server.listenPort, 0);
    EXPECT_EQ(config->detector.name, "camshift");
}

void expectError(const std::string& text, const std::string& fragment)
{
    auto config = parseConfig(text, "bad.yaml");
    ASSERT_FALSE(config) << "accepted: " << text;
    EXPECT_NE(config.error().find(fragment), std::string::npos) << config.error();
    EXPECT_NE(config.error().find("bad.yaml"), std::string::npos) << config.error();
}

TEST(AgentConfig, OutOfRangeNamesKeyAndRange)
{
    expectError("server: {auth: none}\nsafety: {deadman_ms: 5}", "safety.deadman_ms must be an integer in [50, 2000]");
    expectError("server: {auth: none}\nmerlin: {baud: fast}", "merlin.baud must be a number");
    expectError("server: {auth: none}\ncamera: {fps: 0}", "camera.fps");
    expectError("server: {auth: none}\ncamera: {resolution: big}", "camera.resolution");
}

TEST(AgentConfig, UnknownKeysAreErrors)
{
    expectError("server: {auth: none}\nsafety: {deadman: 300}", "unknown key 'safety.deadman'");
    expectError("server: {auth: none}\ncamra: {}", "unknown key 'camra'");
}

TEST(AgentConfig, NonScalarKeysAreErrorsNotAborts)
{
    expectError("{[a]: 1}", "keys of 'the top level' must be plain text");
    expectError("server: {auth: none}\nsafety: {[x, y]: 1}", "keys of 'safety' must be plain text");
    expectError("server: {auth: none}\ndetector: {params: {{a: 1}: 2}}",
                "parameter names must be plain text");
    expectError("server:\n  auth: hmac\n  operators:\n    - {name: bob, {ke}: 00112233445566778899aabbccddeeff}\n",
                "must be plain text");
}

TEST(AgentConfig, NoAuthOnlyOnLoopback)
{
    expectError("server: {auth: none, listen: '0.0.0.0:7400'}", "only allowed");
    EXPECT_TRUE(parseConfig("server: {auth: none, listen: 'localhost:7400'}", "ok.yaml"));
}

TEST(AgentConfig, HmacNeedsOperatorsWithLongKeys)
{
    expectError("server: {auth: hmac}", "server.operators");
    expectError("server: {operators: [{name: bob, key: abcd}]}", "server.operators[0].key");
}

TEST(AgentConfig, TlsIsOnByDefaultWithBoundsDefaults)
{
    auto config = parseConfig("server: {auth: none}", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_TRUE(config->server.tls.enabled);
    EXPECT_TRUE(config->server.tls.certDir.empty());
    EXPECT_EQ(config->server.tls.handshakeTimeoutMs, 5000);
    EXPECT_EQ(config->server.loginTimeoutMs, 5000);
    EXPECT_DOUBLE_EQ(config->server.configSetRatePerS, 10.0);
    EXPECT_EQ(config->server.configSetBurst, 20);
}

TEST(AgentConfig, ParsesTheTransportSecurityKeys)
{
    auto config = parseConfig(R"(
server:
  auth: none
  login_timeout_ms: 1500
  config_set_rate_per_s: 2.5
  config_set_burst: 4
  tls:
    enabled: false
    cert_dir: /var/lib/activelight
    handshake_timeout_ms: 800
)", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_FALSE(config->server.tls.enabled);
    EXPECT_EQ(config->server.tls.certDir, "/var/lib/activelight");
    EXPECT_EQ(config->server.tls.handshakeTimeoutMs, 800);
    EXPECT_EQ(config->server.loginTimeoutMs, 1500);
    EXPECT_DOUBLE_EQ(config->server.configSetRatePerS, 2.5);
    EXPECT_EQ(config->server.configSetBurst, 4);
}

TEST(AgentConfig, TransportSecurityKeysOutOfRangeNameKeyAndRange)
{
    expectError("server: {auth: none, login_timeout_ms: 100}",
                "server.login_timeout_ms must be an integer in [500, 60000], got '100'");
    expectError("server: {auth: none, login_timeout_ms: soon}", "server.login_timeout_ms must be a number in [500, 60000]");
    expectError("server: {auth: none, config_set_rate_per_s: 0}",
                "server.config_set_rate_per_s must be a number in [0.1, 1000], got '0'");
    expectError("server: {auth: none, config_set_burst: 0.5}",
                "server.config_set_burst must be an integer in [1, 1000]");
    expectError("server: {auth: none, tls: {handshake_timeout_ms: 70000}}",
                "server.tls.handshake_timeout_ms must be an integer in [500, 60000], got '70000'");
    expectError("server: {auth: none, tls: {enabled: maybe}}", "server.tls.enabled must be true or false, got 'maybe'");
    expectError("server: {auth: none, tls: {cert_dir: [a, b]}}", "server.tls.cert_dir must be a string");
    expectError("server: {auth: none, tls: {certdir: /x}}", "unknown key 'server.tls.certdir'");
    expectError("server: {auth: none, tls: [1]}", "server.tls must be a mapping");
}

TEST(AgentConfig, FailedLoginLimitKeysParseAndAreChecked)
{
    auto defaults = parseConfig("server: {auth: none}", "ok.yaml");
    ASSERT_TRUE(defaults) << defaults.error();
    EXPECT_EQ(defaults->server.authLimit.maxFailures, 5);
    EXPECT_EQ(defaults->server.authLimit.windowMs, 60000);
    EXPECT_EQ(defaults->server.authLimit.blockMs, 30000);
    EXPECT_EQ(defaults->server.authLimit.blockMaxMs, 900000);
    auto config = parseConfig("server: {auth: none, auth_failures_max: 3, auth_failure_window_ms: 10000, "
                              "auth_block_ms: 500, auth_block_max_ms: 4000}",
                              "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->server.authLimit.maxFailures, 3);
    EXPECT_EQ(config->server.authLimit.windowMs, 10000);
    EXPECT_EQ(config->server.authLimit.blockMs, 500);
    EXPECT_EQ(config->server.authLimit.blockMaxMs, 4000);
    expectError("server: {auth: none, auth_failures_max: 0}",
                "server.auth_failures_max must be an integer in [1, 1000], got '0'");
    expectError("server: {auth: none, auth_failures_max: many}", "server.auth_failures_max must be a number in [1, 1000]");
    expectError("server: {auth: none, auth_failure_window_ms: 10}",
                "server.auth_failure_window_ms must be an integer in [1000, 86400000], got '10'");
    expectError("server: {auth: none, auth_block_ms: -1}",
                "server.auth_block_ms must be an integer in [100, 86400000], got '-1'");
    expectError("server: {auth: none, auth_block_max_ms: 1e12}",
                "server.auth_block_max_ms must be an integer in [100, 86400000]");
    expectError("server: {auth: none, auth_block_ms: 5000, auth_block_max_ms: 1000}",
                "server.auth_block_max_ms must be >= server.auth_block_ms (5000), got 1000");
}

TEST(AgentConfig, StallStopIsParsedAndChecked)
{
    auto config = parseConfig("server: {auth: none}\nsafety: {stall_stop_ms: 120}", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->safety.stallStopMs, 120);
    EXPECT_EQ(SupervisorParams{}.stallStopMs, 150);
    expectError("server: {auth: none}\nsafety: {stall_stop_ms: 20}",
                "safety.stall_stop_ms must be an integer in [40, 2000], got '20'");
    expectError("server: {auth: none}\nsafety: {stall_stop_ms: later}", "safety.stall_stop_ms must be a number");
}

TEST(AgentConfig, SegmentedMaxWidthIsParsedAndChecked)
{
    EXPECT_EQ(DetectorConfig{}.segmentedMaxWidth, 320);
    auto config = parseConfig("server: {auth: none}\ndetector: {segmented_max_width: 0}", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->detector.segmentedMaxWidth, 0);
    config = parseConfig("server: {auth: none}\ndetector: {segmented_max_width: 640}", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->detector.segmentedMaxWidth, 640);
    expectError("server: {auth: none}\ndetector: {segmented_max_width: 32}",
                "detector.segmented_max_width must be 0 (the frame's size) or in [64, 4096], got 32");
    expectError("server: {auth: none}\ndetector: {segmented_max_width: 5000}",
                "detector.segmented_max_width must be an integer in [0, 4096], got '5000'");
}

TEST(AgentConfig, DriveMaxAgeIsParsedAndChecked)
{
    auto config = parseConfig("server: {auth: none, drive_max_age_ms: 120}", "ok.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->server.driveMaxAgeMs, 120);
    EXPECT_EQ(ServerConfig{}.driveMaxAgeMs, 200);
    expectError("server: {auth: none, drive_max_age_ms: 5}",
                "server.drive_max_age_ms must be an integer in [20, 5000], got '5'");
    expectError("server: {auth: none, drive_max_age_ms: [1]}", "server.drive_max_age_ms must be a number");
}

TEST(AgentConfig, PlaintextOnlyOnLoopback)
{
    const std::string ops = "operators: [{name: a, key: 00112233445566778899aabbccddeeff}]";
    expectError("server: {listen: '0.0.0.0:7400', tls: {enabled: false}, " + ops + "}",
                "server.tls.enabled: false (plaintext, --insecure-plaintext) is only allowed when "
                "server.listen is a loopback address, got '0.0.0.0'");
    expectError("server: {listen: '192.168.1.5:7400', tls: {enabled: false}, " + ops + "}", "server.tls.enabled");
    EXPECT_TRUE(parseConfig("server: {listen: '127.0.0.1:7400', tls: {enabled: false}, " + ops + "}", "ok.yaml"));
    EXPECT_TRUE(parseConfig("server: {listen: '[::1]:7400', tls: {enabled: false}, " + ops + "}", "ok.yaml"));
    EXPECT_TRUE(parseConfig("server: {listen: '0.0.0.0:7400', " + ops + "}", "ok.yaml"));
}

TEST(AgentConfig, LoopbackIsParsedNotPrefixMatched)
{
    EXPECT_TRUE(isLoopbackHost("127.0.0.1"));
    EXPECT_TRUE(isLoopbackHost("127.10.20.30"));
    EXPECT_TRUE(isLoopbackHost("::1"));
    EXPECT_TRUE(isLoopbackHost("::ffff:127.0.0.1"));
    EXPECT_TRUE(isLoopbackHost("localhost"));
    EXPECT_FALSE(isLoopbackHost("127.0.0.1.example.org"));
    EXPECT_FALSE(isLoopbackHost("127.evil"));
    EXPECT_FALSE(isLoopbackHost("128.0.0.1"));
    EXPECT_FALSE(isLoopbackHost("0.0.0.0"));
    EXPECT_FALSE(isLoopbackHost("::"));
    EXPECT_FALSE(isLoopbackHost(""));
}

TEST(AgentConfig, ListenParsing)
{
    std::string host;
    std::uint16_t port = 0;
    EXPECT_TRUE(parseListen("[::1]:7400", host, port));
    EXPECT_EQ(host, "::1");
    EXPECT_EQ(port, 7400);
    EXPECT_FALSE(parseListen("nohost", host, port));
    EXPECT_FALSE(parseListen("h:70000", host, port));
    EXPECT_FALSE(parseListen("h:12a", host, port));
}

TEST(AgentConfig, ShippedDefaultFileIsValid)
{
    auto config = loadConfig(std::string(ACTIVELIGHT_SOURCE_DIR) + "/resources/config/agent.yaml");
    ASSERT_TRUE(config) << config.error();
    EXPECT_EQ(config->camera.source, "sim://demo");
    EXPECT_EQ(config->server.listenPort, 7400);
    EXPECT_FALSE(config->server.authRequired);
    EXPECT_EQ(config->safety.deadmanMs, 300);
}

TEST(AgentConfig, MissingFileIsAnError)
{
    auto config = loadConfig("/nonexistent/agent.yaml");
    ASSERT_FALSE(config);
    EXPECT_NE(config.error().find("/nonexistent/agent.yaml"), std::string::npos);
}

TEST(AgentConfig, NotYaml)
{
    expectError("camera: [unclosed", "not valid YAML");
}

}  // namespace
}  // namespace activelight::agent
