// Trust on first use in the main window, on the offscreen platform: the
// operator is shown the agent's fingerprint and must confirm it before
// anything is sent; a pinned agent with another certificate is refused with
// both fingerprints; the connect dialog's expected fingerprint pre-pins.
#include "activelight/console/connection_dialog.h"
#include "activelight/console/main_window.h"
#include "console_fixture.h"
#include "test_agent.h"

#include <QApplication>
#include <QDialogButtonBox>
#include <QLineEdit>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QTemporaryDir>
#include <QTest>
#include <QTimer>

#include <gtest/gtest.h>

#include <memory>

namespace activelight::console::test {
namespace {

class CertificateTrust : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_TRUE(dir_.isValid());
        ASSERT_FALSE(testIdentity(0).fingerprint.isEmpty()) << "the openssl tool could not make a certificate";
        settings_ = std::make_unique<QSettings>(dir_.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
        agent_.authRequired = true;
        agent_.key = "operator key 0123456789";
        ASSERT_TRUE(agent_.listenTls(testIdentity(0)));
        window_ = std::make_unique<MainWindow>(settings_.get());
        window_->connection()->setReconnectDelays(50, 300);
        window_->show();
    }
    void TearDown() override { window_.reset(); }
    QString pinned() const { return KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()); }
    QMessageBox* waitForDialog(const char* name)
    {
        (void)QTest::qWaitFor([&] {
            return window_->certificateDialog() != nullptr &&
                   window_->certificateDialog()->objectName() == QLatin1String(name) &&
                   window_->certificateDialog()->isVisible();
        }, kWaitMs);
        QMessageBox* box = window_->certificateDialog();
        return box != nullptr && box->objectName() == QLatin1String(name) ? box : nullptr;
    }

    QTemporaryDir dir_;
    std::unique_ptr<QSettings> settings_;
    TestAgent agent_;
    std::unique_ptr<MainWindow> window_;
};

TEST_F(CertificateTrust, TheOperatorSeesTheFingerprintAndTrustingItConnects)
{
    window_->connectToAgent(agent_.connectionSettings());
    QMessageBox* box = waitForDialog("agentFirstUseDialog");
    ASSERT_NE(box, nullptr);
    EXPECT_TRUE(box->text().contains(testIdentity(0).fingerprint)) << box->text().toStdString();
    EXPECT_TRUE(box->text().contains(QStringLiteral("127.0.0.1:%1").arg(agent_.port())));
    EXPECT_TRUE(box->text().contains(QStringLiteral("--print-fingerprint")));
    QTest::qWait(200);
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);
    EXPECT_FALSE(window_->connection()->isReady());
    auto* trust = box->findChild<QPushButton*>(QStringLiteral("trustAgentButton"));
    ASSERT_NE(trust, nullptr);
    QTest::mouseClick(trust, Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->isReady(); }, kWaitMs))
        << window_->connection()->lastError().toStdString();
    EXPECT_EQ(pinned(), testIdentity(0).fingerprint);
    EXPECT_EQ(window_->connection()->agentFingerprint(), testIdentity(0).fingerprint);
}

TEST_F(CertificateTrust, DecliningOrEscapingTheQuestionDoesNotConnect)
{
    window_->connectToAgent(agent_.connectionSettings());
    QMessageBox* box = waitForDialog("agentFirstUseDialog");
    ASSERT_NE(box, nullptr);
    // The default button is "Do not connect": Enter, Escape and closing all decline.
    ASSERT_NE(box->defaultButton(), nullptr);
    EXPECT_EQ(box->defaultButton()->objectName(), QStringLiteral("distrustAgentButton"));
    QTest::keyClick(box, Qt::Key_Escape);
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->state() == ConnectionState::Failed; }, kWaitMs));
    QTest::qWait(200);
    EXPECT_TRUE(pinned().isEmpty());
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);
    EXPECT_TRUE(window_->connectionText().contains(QStringLiteral("Failed")) ||
                window_->connection()->lastError().contains(QStringLiteral("did not trust")))
        << window_->connection()->lastError().toStdString();
}

TEST_F(CertificateTrust, APinnedAgentWithAnotherCertificateIsRefusedWithBothFingerprints)
{
    ASSERT_FALSE(testIdentity(1).fingerprint.isEmpty());
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(1).fingerprint);
    window_->connectToAgent(agent_.connectionSettings());
    QMessageBox* box = waitForDialog("agentCertificateMismatchDialog");
    ASSERT_NE(box, nullptr);
    EXPECT_EQ(box->icon(), QMessageBox::Critical);
    EXPECT_TRUE(box->text().contains(testIdentity(0).fingerprint)) << box->text().toStdString();
    EXPECT_TRUE(box->text().contains(testIdentity(1).fingerprint)) << box->text().toStdString();
    EXPECT_EQ(window_->connection()->state(), ConnectionState::Failed);
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);
    EXPECT_EQ(pinned(), testIdentity(1).fingerprint);  // the pin is kept
}

TEST_F(CertificateTrust, APrePinnedAgentConnectsWithoutAsking)
{
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(0).fingerprint);
    window_->connectToAgent(agent_.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->isReady(); }, kWaitMs));
    EXPECT_EQ(window_->certificateDialog(), nullptr);
}

TEST(ConnectionDialogFingerprint, TheExpectedFingerprintIsParsedAndBadTextIsRefused)
{
    QTemporaryDir dir;
    QSettings settings(dir.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
    RecentAgent initial;
    initial.host = QStringLiteral("127.0.0.1");
    initial.port = 7400;
    ConnectionDialog dialog(&settings, initial);
    auto* field = dialog.findChild<QLineEdit*>(QStringLiteral("expectedFingerprint"));
    ASSERT_NE(field, nullptr);
    const QString plainHex = QString(testIdentity(0).fingerprint).remove(QLatin1Char(':')).toLower();
    field->setText(plainHex);
    dialog.accept();
    EXPECT_EQ(dialog.result(), QDialog::Accepted);
    EXPECT_EQ(dialog.connectionSettings().expectedFingerprint, testIdentity(0).fingerprint);

    ConnectionDialog bad(&settings, initial);
    bad.findChild<QLineEdit*>(QStringLiteral("expectedFingerprint"))->setText(QStringLiteral("AB:CD"));
    QString warning;
    QTimer::singleShot(0, [&] {
        // The refusal is a modal warning naming the field; close it.
        if (auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget())) {
            warning = box->text();
            box->close();
        }
    });
    bad.accept();
    EXPECT_NE(bad.result(), QDialog::Accepted);
    EXPECT_TRUE(warning.contains(QStringLiteral("Expected fingerprint"))) << warning.toStdString();
    EXPECT_TRUE(warning.contains(QStringLiteral("64 hex digits"))) << warning.toStdString();
}

}  // namespace
}  // namespace activelight::console::test
