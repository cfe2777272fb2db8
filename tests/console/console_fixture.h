// Shared fixture: a MainWindow connected to a TestAgent on loopback, with
// settings in a temporary INI file.
#pragma once

#include "activelight/console/main_window.h"
#include "activelight/console/teleop_controller.h"
#include "activelight/console/tuning_panel.h"
#include "test_agent.h"

#include <QApplication>
#include <QPushButton>
#include <QSettings>
#include <QTemporaryDir>
#include <QTest>

#include <gtest/gtest.h>

#include <memory>

namespace activelight::console::test {

// Generous: the machine running the suite may be busy with other builds.
inline constexpr int kWaitMs = 10000;

class ConsoleFixture : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_TRUE(dir_.isValid());
        settings_ = std::make_unique<QSettings>(dir_.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
        agent_ = std::make_unique<TestAgent>();
        ASSERT_TRUE(agent_->listen());
        window_ = std::make_unique<MainWindow>(settings_.get());
        window_->connection()->setReconnectDelays(50, 300);
        window_->show();
    }

    void TearDown() override
    {
        window_.reset();
        agent_.reset();
    }

    void connectWindow()
    {
        window_->connectToAgent(agent_->connectionSettings(QStringLiteral("tester")));
        ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->isReady(); }, kWaitMs));
    }

    void takeControl()
    {
        QTest::mouseClick(window_->controlButton(), Qt::LeftButton);
        ASSERT_TRUE(QTest::qWaitFor([&] { return window_->teleop()->isControlling(); }, kWaitMs));
    }

    int drives() const { return agent_->count(proto::Envelope::kDrive); }
    int stops() const { return agent_->count(proto::Envelope::kStop); }

    QTemporaryDir dir_;
    std::unique_ptr<QSettings> settings_;
    std::unique_ptr<TestAgent> agent_;
    std::unique_ptr<MainWindow> window_;
};

}  // namespace activelight::console::test
