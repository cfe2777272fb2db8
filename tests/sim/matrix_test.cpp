// The thesis matrix: every table present, unique readable folders, valid scenarios.
#include "activelight/sim/matrix.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

using namespace activelight::sim;

TEST(Matrix, CoversEveryTableOnceWithUniqueFolders)
{
    const auto runs = thesisMatrix(2);
    std::set<std::string> names;
    std::map<std::string, int> perTable;
    for (const auto& s : runs) {
        EXPECT_TRUE(names.insert(s.folderName()).second) << s.folderName();
        for (const auto& t : s.tables) {
            ++perTable[t];
        }
        auto again = parseScenario(scenarioToYaml(s), s.name);
        ASSERT_TRUE(again) << again.error();
        EXPECT_EQ(again->folderName(), s.folderName());
    }
    EXPECT_EQ(perTable["5"], 2 * 4);
    EXPECT_EQ(perTable["6"], 2 * 5);
    EXPECT_EQ(perTable["7"], 2 * 5);
    EXPECT_EQ(perTable["8"], 2 * 5);
    EXPECT_EQ(perTable["9"], 2 * 5);
    EXPECT_EQ(perTable["10"], 2 * 2);
    EXPECT_EQ(perTable["11"], 2 * 4);
    EXPECT_EQ(perTable["13"], 2 * 5);
    EXPECT_EQ(perTable["14"], 2 * 2);
    EXPECT_EQ(perTable["15"], 2 * 20);
    EXPECT_EQ(perTable["16"], 2 * 12);
    EXPECT_EQ(perTable["clear"], 2 * 100);
}
