// isClipDir/findClips: clip folders found recursively, sorted, not searched inside.
#include "media_test_util.h"

#include <gtest/gtest.h>

namespace activelight::media {
namespace {

void makeClipFiles(const std::filesystem::path& dir)
{
    std::filesystem::create_directories(dir);
    testing::writeFile((dir / "video.avi").string(), "x");
    testing::writeFile((dir / "meta.json").string(), "{}");
}

TEST(FindClips, FindsClipFoldersRecursivelyInOrder)
{
    testing::TempDir tmp;
    makeClipFiles(tmp.path() / "set/b_clip");
    makeClipFiles(tmp.path() / "set/a_clip");
    makeClipFiles(tmp.path() / "set/deeper/c_clip");
    makeClipFiles(tmp.path() / "set/a_clip/inner");  // inside a clip: not searched
    std::filesystem::create_directories(tmp.path() / "set/empty");
    testing::writeFile(tmp.sub("set/only_video/video.avi"), "x");
    const auto clips = findClips(tmp.sub("set"));
    ASSERT_EQ(clips.size(), 3U);
    EXPECT_EQ(clips[0], tmp.sub("set/a_clip"));
    EXPECT_EQ(clips[1], tmp.sub("set/b_clip"));
    EXPECT_EQ(clips[2], tmp.sub("set/deeper/c_clip"));
}

TEST(FindClips, ClipItselfIsReturnedAlone)
{
    testing::TempDir tmp;
    makeClipFiles(tmp.path() / "clip");
    EXPECT_TRUE(isClipDir(tmp.sub("clip")));
    EXPECT_EQ(findClips(tmp.sub("clip")), std::vector<std::string>{tmp.sub("clip")});
}

TEST(FindClips, MissingRootGivesNoClips)
{
    testing::TempDir tmp;
    EXPECT_FALSE(isClipDir(tmp.sub("nothing")));
    EXPECT_TRUE(findClips(tmp.sub("nothing")).empty());
}

}  // namespace
}  // namespace activelight::media
