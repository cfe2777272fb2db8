// TelemetryPanel and the drive state: stop reasons in words, plots fed by frames.
#include "activelight/console/plot_widget.h"
#include "activelight/console/telemetry_panel.h"
#include "activelight/console/teleop_panel.h"
#include "console_fixture.h"

#include <QLabel>

namespace activelight::console::test {
namespace {

using Telemetry = ConsoleFixture;

TEST_F(Telemetry, StopReasonsAreShownInWords)
{
    connectWindow();
    proto::Envelope e;
    auto* drive = e.mutable_status()->mutable_drive();
    drive->add_stop_reasons(proto::STOP_REASON_OBSTACLE);
    drive->add_stop_reasons(proto::STOP_REASON_DEADMAN);
    agent_->send(e);
    ASSERT_TRUE(QTest::qWaitFor([&] {
        return window_->teleopPanel()->stopReasonsText().contains(QStringLiteral("Obstacle in the direction of travel"));
    }, kWaitMs));
    EXPECT_TRUE(window_->teleopPanel()->stopReasonsText().contains(QStringLiteral("drive commands stopped arriving")));

    drive->clear_stop_reasons();
    drive->set_estop_latched(true);
    drive->add_stop_reasons(proto::STOP_REASON_ESTOP);
    agent_->send(e);
    // A latch reported by the agent shows on the e-stop button even if this console did not press it.
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->estopButton()->text().contains(QStringLiteral("LATCHED")); }, kWaitMs));
}

TEST_F(Telemetry, RoverTelemetryAndFramesFeedThePanel)
{
    connectWindow();
    proto::Envelope t;
    t.mutable_telemetry()->set_battery_v(23.7);
    t.mutable_telemetry()->set_wheel_speed_mps(0.42);
    for (double r : {1.5, 2.0, 0.0, 3.25}) {
        t.mutable_telemetry()->add_ultrasonic_m(r);
    }
    agent_->send(t);
    auto labelsContain = [&](const QString& text) {
        for (QLabel* l : window_->telemetryPanel()->findChildren<QLabel*>()) {
            if (l->text().contains(text)) {
                return true;
            }
        }
        return false;
    };
    ASSERT_TRUE(QTest::qWaitFor([&] { return labelsContain(QStringLiteral("23.70 V")); }, kWaitMs));
    EXPECT_TRUE(labelsContain(QStringLiteral("0.42 m/s")));
    EXPECT_TRUE(labelsContain(QStringLiteral("3.25 m")));

    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->clock().hasEstimate(); }, kWaitMs));
    agent_->sendBundle(makeBundle(1, true));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->telemetryPanel()->confidencePlot()->sampleCount() == 1; }, kWaitMs));
    EXPECT_NEAR(window_->telemetryPanel()->confidencePlot()->lastValue(), 0.9, 1e-6);
    EXPECT_DOUBLE_EQ(window_->telemetryPanel()->detectLatencyPlot()->lastValue(), 1.5);
    // The bundle was stamped 20 ms before it was sent: the end-to-end figure includes that.
    EXPECT_EQ(window_->telemetryPanel()->endToEndPlot()->sampleCount(), 1);
    EXPECT_GE(window_->telemetryPanel()->endToEndPlot()->lastValue(), 15.0);
}

TEST_F(Telemetry, ServerCountersAreShownAndNonZeroAlarmsStandOut)
{
    connectWindow();
    auto label = [&](const char* name) {
        QLabel* l = window_->telemetryPanel()->findChild<QLabel*>(QLatin1String(name));
        return l != nullptr ? l->text() : QStringLiteral("(no label %1)").arg(QLatin1String(name));
    };
    // An agent without the counters leaves the rows empty.
    proto::Envelope old;
    old.mutable_status()->set_cpu_percent(1.0);
    agent_->send(old);
    ASSERT_TRUE(QTest::qWaitFor([&] { return label("serverSessions") == QStringLiteral("—") &&
                                             !window_->telemetryPanel()->findChildren<QLabel*>().isEmpty(); },
                                kWaitMs));
    proto::Envelope e;
    proto::ServerCounters* s = e.mutable_status()->mutable_server();
    s->set_connections_open(2);
    s->set_connections_accepted(15);
    s->set_connections_refused(3);
    s->set_addresses_blocked(1);
    s->set_address_blocks(2);
    s->set_auth_failures(11);
    s->set_login_timeouts(0);
    s->set_messages_rejected(4);
    s->set_config_sets_rate_limited(0);
    s->set_tls_handshake_failures(6);
    s->set_tls_session_errors(0);
    s->set_bundles_sent(1200);
    s->set_bundles_skipped(5);
    s->set_drives_stale(7);
    e.mutable_status()->set_agent_stalls(1);
    agent_->send(e);
    ASSERT_TRUE(QTest::qWaitFor([&] { return label("serverSessions").contains(QStringLiteral("2 open")); }, kWaitMs));
    EXPECT_TRUE(label("serverSessions").contains(QStringLiteral("15 accepted")));
    EXPECT_TRUE(label("serverSessions").contains(QStringLiteral("3 refused")));
    EXPECT_TRUE(label("serverLogins").contains(QStringLiteral("11 failed")));
    EXPECT_TRUE(label("serverLogins").contains(QStringLiteral("0 timed out")));
    EXPECT_TRUE(label("serverLogins").contains(QStringLiteral("1 addresses blocked now")));
    EXPECT_TRUE(label("serverLogins").contains(QStringLiteral("(2 blocks)")));
    EXPECT_TRUE(label("serverMessages").contains(QStringLiteral("4 rejected")));
    EXPECT_TRUE(label("serverMessages").contains(QStringLiteral("bold'>7 stale Drives")));
    EXPECT_TRUE(label("serverTls").contains(QStringLiteral("6 failed handshakes")));
    EXPECT_TRUE(label("serverTls").contains(QStringLiteral("0 session errors")));
    EXPECT_TRUE(label("serverFrames").contains(QStringLiteral("1200 sent, 5 skipped")));
    // Non-zero failure counters are highlighted, zero ones are not.
    EXPECT_TRUE(label("serverLogins").contains(QStringLiteral("font-weight:bold'>11 failed")))
        << label("serverLogins").toStdString();
    EXPECT_FALSE(label("serverLogins").contains(QStringLiteral("bold'>0 timed out")));
    bool stalls = false;
    for (QLabel* l : window_->telemetryPanel()->findChildren<QLabel*>()) {
        stalls = stalls || l->text().contains(QStringLiteral("1 stalls"));
    }
    EXPECT_TRUE(stalls);
}

}  // namespace
}  // namespace activelight::console::test
