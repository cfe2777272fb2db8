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

TEST_F(Telemetry, DegradedCalibrationIsAWarningTheOperatorCannotMiss)
{
    connectWindow();
    auto label = [&] {
        QLabel* l = window_->telemetryPanel()->findChild<QLabel*>(QStringLiteral("detectorCalibration"));
        return l;
    };
    ASSERT_NE(label(), nullptr);
    const auto send = [&](const std::string& mode, bool degraded, const std::string& summary, bool ready = true) {
        proto::Envelope e;
        proto::Status* st = e.mutable_status();
        st->set_detector("lattice");
        st->set_detector_ready(ready);
        st->set_detect_fps(static_cast<double>(summary.size()));  // tells the Status messages apart
        proto::DetectorCalibration* c = st->mutable_calibration();
        c->set_mode(mode);
        c->set_degraded(degraded);
        c->set_summary(summary);
        c->set_pattern_dots(400);
        c->set_valid_dots(396);
        c->set_reliable_dots(mode == "weak_pattern" ? 0 : 380);
        agent_->send(e);
    };
    const auto shows = [&](const QString& text) {
        return QTest::qWaitFor([&] { return label()->text().contains(text); }, kWaitMs);
    };

    // A spot lattice: its mode in words, the dots, no warning; the banner says the path is clear.
    send("spot_lattice", false, "spot lattice matched dot by dot");
    ASSERT_TRUE(shows(QStringLiteral("spot lattice, indexed from the spots"))) << label()->text().toStdString();
    EXPECT_TRUE(label()->text().contains(QStringLiteral("396 watched / 380 reliable of 400 dots")));
    EXPECT_FALSE(label()->text().contains(QStringLiteral("not the full obstacle detection")));
    EXPECT_EQ(label()->toolTip(), QStringLiteral("spot lattice matched dot by dot"));
    EXPECT_TRUE(window_->calibrationWarning().isEmpty());
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("Path clear"))) << window_->bannerText().toStdString();

    // A weak pattern: a red warning with what it cannot see, in the panel and in the banner.
    const std::string weak = "weak pattern: only light lost or gained from blocks of 3x3 / 6x6 dots is seen: no heights";
    send("weak_pattern", true, weak);
    ASSERT_TRUE(shows(QStringLiteral("not the full obstacle detection"))) << label()->text().toStdString();
    EXPECT_TRUE(label()->text().contains(QStringLiteral("WEAK PATTERN")));
    EXPECT_TRUE(label()->text().contains(QStringLiteral("color:#ff5050")));
    EXPECT_TRUE(label()->text().contains(QStringLiteral("no heights")));
    EXPECT_EQ(label()->toolTip(), QString::fromStdString(weak));
    EXPECT_TRUE(window_->calibrationWarning().contains(QStringLiteral("WEAK PATTERN")));
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("WEAK PATTERN"))) << window_->bannerText().toStdString();
    EXPECT_FALSE(window_->bannerText().contains(QStringLiteral("Path clear")));
    EXPECT_FALSE(window_->bannerWarning());  // not an obstacle alarm

    // Block-coded frames are degraded even from an agent that did not say so.
    send("block_coded", false, "heavily block-coded frames");
    ASSERT_TRUE(shows(QStringLiteral("HEAVILY BLOCK-CODED"))) << label()->text().toStdString();
    EXPECT_TRUE(label()->text().contains(QStringLiteral("not the full obstacle detection")));
    EXPECT_TRUE(window_->calibrationWarning().contains(QStringLiteral("BLOCK-CODED")));

    // Back to a normal calibration: the warning goes.
    send("rig_lattice", false, "spot lattice (the rig's pattern placed)");
    ASSERT_TRUE(shows(QStringLiteral("placed by the rig"))) << label()->text().toStdString();
    EXPECT_TRUE(window_->calibrationWarning().isEmpty());
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("Path clear")));

    // Unknown modes from a newer agent are shown as sent (escaped), degraded when it says so.
    send("<i>future</i>", false, "x");
    ASSERT_TRUE(shows(QStringLiteral("&lt;i&gt;future&lt;/i&gt;"))) << label()->text().toStdString();
    EXPECT_FALSE(label()->text().contains(QStringLiteral("not the full obstacle detection")));
    send("future_mode", true, "xy");
    ASSERT_TRUE(shows(QStringLiteral("future_mode"))) << label()->text().toStdString();
    EXPECT_TRUE(label()->text().contains(QStringLiteral("not the full obstacle detection")));
    EXPECT_TRUE(window_->calibrationWarning().contains(QStringLiteral("future_mode")));

    // Not calibrated, and an agent from before the modes.
    send("none", false, "", false);
    ASSERT_TRUE(shows(QStringLiteral("not calibrated"))) << label()->text().toStdString();
    EXPECT_TRUE(window_->calibrationWarning().isEmpty());
    proto::Envelope old;
    old.mutable_status()->set_detector("lattice");
    old.mutable_status()->set_detector_ready(true);
    agent_->send(old);
    ASSERT_TRUE(QTest::qWaitFor([&] { return label()->text() == QStringLiteral("—"); }, kWaitMs))
        << label()->text().toStdString();
    EXPECT_TRUE(window_->calibrationWarning().isEmpty());
}

}  // namespace
}  // namespace activelight::console::test
