// Recognising clip folders and searching directory trees for them.
#include "activelight/media/clip.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace activelight::media {

namespace fs = std::filesystem;

bool isClipDir(const std::string& dir)
{
    std::error_code ec;
    return fs::is_regular_file(fs::path(dir) / "video.avi", ec) && fs::is_regular_file(fs::path(dir) / "meta.json", ec);
}

std::vector<std::string> findClips(const std::string& root)
{
    if (isClipDir(root)) {
        return {root};
    }
    std::vector<std::string> clips;
    std::error_code ec;
    fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec);
    for (const fs::recursive_directory_iterator end; !ec && it != end; it.increment(ec)) {
        if (!it->is_directory(ec) || it->is_symlink(ec)) {
            continue;
        }
        const std::string path = it->path().string();
        if (isClipDir(path)) {
            clips.push_back(path);
            it.disable_recursion_pending();  // a clip's own files are not searched
        }
    }
    std::sort(clips.begin(), clips.end());
    return clips;
}

}  // namespace activelight::media
