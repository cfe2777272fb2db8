// TuningPanel: controls built from descriptors, slider moves send ConfigSet,
// agent rejections shown next to the control, profiles saved and loaded.
#include "activelight/console/tuning_panel.h"
#include "console_fixture.h"

#include <QCheckBox>
#include <QComboBox>
#include <QSlider>

namespace activelight::console::test {
namespace {

using Tuning = ConsoleFixture;
using E = proto::Envelope;

const proto::ParamValue* findValue(const proto::ConfigSet& set, const std::string& name)
{
    for (const auto& v : set.values()) {
        if (v.name() == name) {
            return &v;
        }
    }
    return nullptr;
}

TEST_F(Tuning, ControlsAreBuiltFromDescriptors)
{
    connectWindow();
    TuningPanel* panel = window_->tuningPanel();
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->controlCount() == 4; }, kWaitMs));
    EXPECT_NE(qobject_cast<QComboBox*>(panel->controlFor(QStringLiteral("detector.method"))), nullptr);
    EXPECT_NE(qobject_cast<QSlider*>(panel->controlFor(QStringLiteral("segment.hsv.hue_low"))), nullptr);
    EXPECT_NE(qobject_cast<QSlider*>(panel->controlFor(QStringLiteral("segment.adaptive.block_size"))), nullptr);
    EXPECT_NE(qobject_cast<QCheckBox*>(panel->controlFor(QStringLiteral("detector.lattice.enabled_rules"))), nullptr);
    auto* method = qobject_cast<QComboBox*>(panel->controlFor(QStringLiteral("detector.method")));
    EXPECT_EQ(method->count(), 5);
    EXPECT_EQ(method->currentText(), QStringLiteral("lattice"));
    EXPECT_DOUBLE_EQ(panel->valueFor(QStringLiteral("segment.hsv.hue_low")).toDouble(), 170.0);
    EXPECT_FALSE(panel->controlFor(QStringLiteral("segment.hsv.hue_low"))->isEnabled());  // watching only
}

TEST_F(Tuning, SliderMoveSendsConfigSet)
{
    connectWindow();
    takeControl();
    TuningPanel* panel = window_->tuningPanel();
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->controlCount() == 4; }, kWaitMs));
    auto* hue = qobject_cast<QSlider*>(panel->controlFor(QStringLiteral("segment.hsv.hue_low")));
    ASSERT_NE(hue, nullptr);
    hue->setValue(150);
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent_->count(E::kConfigSet) >= 1; }, kWaitMs));
    const auto set = agent_->all(E::kConfigSet).back().config_set();
    const proto::ParamValue* v = findValue(set, "segment.hsv.hue_low");
    ASSERT_NE(v, nullptr);
    EXPECT_DOUBLE_EQ(v->double_value(), 150.0);
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->revision() == 2; }, kWaitMs));
    EXPECT_TRUE(panel->errorFor(QStringLiteral("segment.hsv.hue_low")).isEmpty());
}

TEST_F(Tuning, RejectionIsShownNextToTheControl)
{
    agent_->mustBeOdd.insert("segment.adaptive.block_size");
    connectWindow();
    takeControl();
    TuningPanel* panel = window_->tuningPanel();
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->controlCount() == 4; }, kWaitMs));
    auto* block = qobject_cast<QSlider*>(panel->controlFor(QStringLiteral("segment.adaptive.block_size")));
    ASSERT_NE(block, nullptr);
    block->setValue(block->value() + 1);  // 11 -> 12, even
    ASSERT_TRUE(QTest::qWaitFor([&] { return !panel->errorFor(QStringLiteral("segment.adaptive.block_size")).isEmpty(); }, kWaitMs));
    EXPECT_TRUE(panel->errorFor(QStringLiteral("segment.adaptive.block_size")).contains(QStringLiteral("must be odd")));
    // The refused set was atomic: the panel goes back to the agent's value.
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->valueFor(QStringLiteral("segment.adaptive.block_size")).toLongLong() == 11; }, kWaitMs));
    // A valid value clears the error.
    block->setValue(13 - 3);  // ticks count from the minimum, 3: this is 13, odd
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->errorFor(QStringLiteral("segment.adaptive.block_size")).isEmpty(); }, kWaitMs));
}

TEST_F(Tuning, ProfilesSaveAndLoad)
{
    connectWindow();
    takeControl();
    TuningPanel* panel = window_->tuningPanel();
    panel->setProfileDirectory(dir_.filePath(QStringLiteral("profiles")));
    ASSERT_TRUE(QTest::qWaitFor([&] { return panel->controlCount() == 4; }, kWaitMs));
    QString error;
    ASSERT_TRUE(panel->saveProfile(QStringLiteral("dusty sand"), &error)) << error.toStdString();
    EXPECT_TRUE(panel->profileNames().contains(QStringLiteral("dusty_sand")));
    agent_->clearReceived();
    ASSERT_TRUE(panel->loadProfile(QStringLiteral("dusty_sand"), &error)) << error.toStdString();
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent_->count(E::kConfigSet) == 1; }, kWaitMs));
    const auto set = agent_->all(E::kConfigSet).front().config_set();
    EXPECT_EQ(set.values_size(), 4);
    const proto::ParamValue* method = findValue(set, "detector.method");
    ASSERT_NE(method, nullptr);
    EXPECT_EQ(method->string_value(), "lattice");
}

}  // namespace
}  // namespace activelight::console::test

namespace activelight::console {
namespace {

TEST(HueRange, WrapsThroughZeroForRed)
{
    EXPECT_TRUE(hueInRange(170, 10, 175));
    EXPECT_TRUE(hueInRange(170, 10, 0));
    EXPECT_TRUE(hueInRange(170, 10, 10));
    EXPECT_FALSE(hueInRange(170, 10, 90));
    EXPECT_TRUE(hueInRange(20, 40, 30));
    EXPECT_FALSE(hueInRange(20, 40, 10));
}

}  // namespace
}  // namespace activelight::console
