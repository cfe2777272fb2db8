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

}  // namespace
}  // namespace activelight::console::test
