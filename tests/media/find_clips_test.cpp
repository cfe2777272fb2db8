// isClipDir/findClips: clip folders found recursively, sorted, not searched inside,
// linked folders followed once.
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

TEST(FindClips, FollowsLinkedFoldersOnceEvenInCycles)
{
    testing::TempDir tmp;
    namespace fs = std::filesystem;
    makeClipFiles(tmp.path() / "store/x_clip");
    makeClipFiles(tmp.path() / "store/more/y_clip");
    makeClipFiles(tmp.path() / "set/a_clip");
    fs::create_directory_symlink(tmp.path() / "store/x_clip", tmp.path() / "set/b_link");
    fs::create_directory_symlink(tmp.path() / "store/more", tmp.path() / "set/c_more");
    fs::create_directory_symlink(tmp.path() / "store/more", tmp.path() / "set/d_more_again");
    fs::create_directory_symlink(tmp.path() / "set", tmp.path() / "set/e_loop");
    fs::create_directory_symlink(tmp.path() / "store/gone", tmp.path() / "set/f_dangling");
    fs::create_symlink(tmp.path() / "store/x_clip/meta.json", tmp.path() / "set/g_file_link");
    const auto clips = findClips(tmp.sub("set"));
    ASSERT_EQ(clips.size(), 3U);
    EXPECT_EQ(clips[0], tmp.sub("set/a_clip"));
    EXPECT_EQ(clips[1], tmp.sub("set/b_link"));
    EXPECT_EQ(clips[2], tmp.sub("set/c_more/y_clip"));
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
