// RecordingPanel: start/stop the agent's recorder, clip name and duration shown.
#include "activelight/console/recording_panel.h"
#include "console_fixture.h"

#include <QLineEdit>

namespace activelight::console::test {
namespace {

using Recording = ConsoleFixture;

TEST_F(Recording, StartAndStopShowTheClip)
{
    connectWindow();
    RecordingPanel* panel = window_->recordingPanel();
    auto* button = panel->findChild<QPushButton*>();
    ASSERT_NE(button, nullptr);
    EXPECT_FALSE(button->isEnabled());  // watching only
    takeControl();
    ASSERT_TRUE(button->isEnabled());
    panel->findChild<QLineEdit*>()->setText(QStringLiteral("rock_run"));
    QTest::mouseClick(button, Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->isRecording(); }, kWaitMs));
    ASSERT_EQ(agent_->count(proto::Envelope::kRecordStart), 1);
    EXPECT_EQ(agent_->all(proto::Envelope::kRecordStart).front().record_start().name(), "rock_run");
    EXPECT_TRUE(panel->stateText().contains(QStringLiteral("rock_run")));
    QTest::mouseClick(button, Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return !panel->isRecording(); }, kWaitMs));
    EXPECT_TRUE(panel->stateText().contains(QStringLiteral("2.5 s")));
    EXPECT_TRUE(panel->stateText().contains(QStringLiteral("75 frames")));
}

}  // namespace
}  // namespace activelight::console::test
