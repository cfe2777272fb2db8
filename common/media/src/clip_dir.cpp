// Recognising clip folders and searching directory trees for them.
#include "activelight/media/clip.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <system_error>

namespace activelight::media {

namespace fs = std::filesystem;

bool isClipDir(const std::string& dir)
{
    std::error_code ec;
    return fs::is_regular_file(fs::path(dir) / "video.avi", ec) && fs::is_regular_file(fs::path(dir) / "meta.json", ec);
}

namespace {

// Depth-first over `dir`'s sub-folders in name order, symbolic links to
// folders followed; a folder already visited under its canonical path (a
// link cycle, or a second link to the same folder) is not searched again.
void searchClips(const fs::path& dir, std::set<fs::path>& visited, std::vector<std::string>& clips)
{
    std::error_code ec;
    const fs::path real = fs::canonical(dir, ec);
    if (ec || !visited.insert(real).second) {
        return;
    }
    if (isClipDir(dir.string())) {
        clips.push_back(dir.string());
        return;  // a clip's own files are not searched
    }
    std::vector<fs::path> subdirs;
    fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
    for (const fs::directory_iterator end; !ec && it != end; it.increment(ec)) {
        std::error_code entryEc;
        if (it->is_directory(entryEc)) {  // follows links; false for a dangling one
            subdirs.push_back(it->path());
        }
    }
    std::sort(subdirs.begin(), subdirs.end());
    for (const fs::path& sub : subdirs) {
        searchClips(sub, visited, clips);
    }
}

}  // namespace

std::vector<std::string> findClips(const std::string& root)
{
    if (isClipDir(root)) {
        return {root};
    }
    std::vector<std::string> clips;
    std::set<fs::path> visited;
    searchClips(fs::path(root), visited, clips);
    std::sort(clips.begin(), clips.end());
    return clips;
}

}  // namespace activelight::media
