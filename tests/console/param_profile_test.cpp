// Terrain profile JSON: round trip, typing by descriptor, clear errors.
#include "activelight/console/param_profile.h"

#include "test_agent.h"

#include <gtest/gtest.h>

namespace activelight::console {
namespace {

std::vector<proto::ParamDescriptor> descriptors()
{
    const proto::ConfigState s = test::makeConfig();
    return {s.descriptors().begin(), s.descriptors().end()};
}

TEST(ParamProfile, RoundTripsEveryType)
{
    const proto::ConfigState s = test::makeConfig();
    const std::vector<proto::ParamValue> values(s.values().begin(), s.values().end());
    const QByteArray json = profileToJson(QStringLiteral("sand"), values);
    auto parsed = profileFromJson(json, descriptors());
    ASSERT_TRUE(parsed) << parsed.error();
    EXPECT_EQ(parsed->name, QStringLiteral("sand"));
    ASSERT_EQ(parsed->values.size(), values.size());
    for (const auto& v : parsed->values) {
        const auto it = std::find_if(values.begin(), values.end(), [&](const auto& o) { return o.name() == v.name(); });
        ASSERT_NE(it, values.end());
        EXPECT_EQ(it->SerializeAsString(), v.SerializeAsString()) << v.name();
    }
    EXPECT_TRUE(parsed->skipped.isEmpty());
}

TEST(ParamProfile, UnknownKeysAreSkippedNotFatal)
{
    const QByteArray json = R"({"format":"activelight-terrain-profile","version":1,"name":"x",
        "values":{"segment.hsv.hue_low":12,"detector.future_knob":3}})";
    auto parsed = profileFromJson(json, descriptors());
    ASSERT_TRUE(parsed) << parsed.error();
    EXPECT_EQ(parsed->values.size(), 1u);
    EXPECT_EQ(parsed->skipped, QStringList{QStringLiteral("detector.future_knob")});
}

TEST(ParamProfile, WrongTypesAreNamed)
{
    const QByteArray notInt = R"({"format":"activelight-terrain-profile","version":1,
        "values":{"segment.adaptive.block_size":11.5}})";
    auto a = profileFromJson(notInt, descriptors());
    ASSERT_FALSE(a);
    EXPECT_NE(a.error().find("segment.adaptive.block_size"), std::string::npos);
    EXPECT_NE(a.error().find("integer"), std::string::npos);

    const QByteArray notBool = R"({"format":"activelight-terrain-profile","version":1,
        "values":{"detector.lattice.enabled_rules":"yes"}})";
    auto b = profileFromJson(notBool, descriptors());
    ASSERT_FALSE(b);
    EXPECT_NE(b.error().find("true or false"), std::string::npos);
}

TEST(ParamProfile, RejectsOtherFilesAndBadJson)
{
    EXPECT_FALSE(profileFromJson("not json", descriptors()));
    EXPECT_FALSE(profileFromJson(R"({"format":"something-else","version":1,"values":{}})", descriptors()));
    EXPECT_FALSE(profileFromJson(R"({"format":"activelight-terrain-profile","version":2,"values":{}})", descriptors()));
    EXPECT_FALSE(profileFromJson(R"({"format":"activelight-terrain-profile","version":1,"values":[]})", descriptors()));
}

TEST(ParamProfile, FileNamesAreSafe)
{
    EXPECT_EQ(profileFileName(QStringLiteral("dusty sand/../x")), QStringLiteral("dusty_sand____x.json"));
    EXPECT_EQ(profileFileName(QStringLiteral("  ")), QStringLiteral("profile.json"));
}

}  // namespace
}  // namespace activelight::console
