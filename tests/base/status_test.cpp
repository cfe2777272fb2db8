// Tests of Status and Expected<T>.
#include "activelight/base/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace activelight {
namespace {

TEST(Status, DefaultIsOkWithEmptyMessage)
{
    const Status s;
    EXPECT_TRUE(s.isOk());
    EXPECT_TRUE(static_cast<bool>(s));
    EXPECT_EQ(s.message(), "");
}

TEST(Status, ErrorCarriesMessage)
{
    const Status s = Status::error("meta.json: key 'fps' must be in (0, 120]");
    EXPECT_FALSE(s.isOk());
    EXPECT_EQ(s.message(), "meta.json: key 'fps' must be in (0, 120]");
}

TEST(Expected, HoldsValue)
{
    Expected<int> e(42);
    ASSERT_TRUE(e.hasValue());
    EXPECT_EQ(*e, 42);
    EXPECT_TRUE(e.status().isOk());
    EXPECT_EQ(e.error(), "");
}

TEST(Expected, HoldsErrorAndReportsIt)
{
    Expected<std::string> e(Status::error("clip/video.avi: truncated at frame 7"));
    EXPECT_FALSE(e.hasValue());
    EXPECT_EQ(e.error(), "clip/video.avi: truncated at frame 7");
    EXPECT_FALSE(e.status().isOk());
}

TEST(Expected, MovesOutMoveOnlyValues)
{
    Expected<std::unique_ptr<int>> e(std::make_unique<int>(7));
    ASSERT_TRUE(e);
    std::unique_ptr<int> p = std::move(e).value();
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(*p, 7);
}

}  // namespace
}  // namespace activelight
