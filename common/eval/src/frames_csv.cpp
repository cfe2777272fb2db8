// Per-frame CSV writer and the per-method file naming.
#include "activelight/eval/frames_csv.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace activelight::eval {

namespace {

std::string csvField(const std::string& text)
{
    if (text.find_first_of(",\"\r\n") == std::string::npos) {
        return text;
    }
    std::string quoted = "\"";
    for (const char c : text) {
        quoted += c;
        if (c == '"') {
            quoted += '"';
        }
    }
    return quoted + "\"";
}

}  // namespace

std::string clipName(const std::string& clipDir)
{
    std::string dir = clipDir;
    while (dir.size() > 1 && dir.back() == '/') {
        dir.pop_back();
    }
    const std::size_t slash = dir.rfind('/');
    return slash == std::string::npos || dir.size() == 1 ? dir : dir.substr(slash + 1);
}

std::string perMethodPath(const std::string& path, const std::string& method)
{
    const std::size_t slash = path.rfind('/');
    const std::size_t nameStart = slash == std::string::npos ? 0 : slash + 1;
    const std::size_t dot = path.rfind('.');
    // A dot that starts the file name (".csv") is a hidden file, not an extension.
    if (dot == std::string::npos || dot <= nameStart) {
        return path + "_" + method;
    }
    return path.substr(0, dot) + "_" + method + path.substr(dot);
}

std::string formatFramesCsv(const std::vector<FramesCsvClip>& clips)
{
    std::string out = std::string(kFramesCsvHeader) + "\n";
    char tail[96];
    for (const FramesCsvClip& clip : clips) {
        if (clip.frames == nullptr) {
            continue;
        }
        const std::string name = csvField(clip.clip);
        for (std::size_t i = 0; i < clip.frames->size(); ++i) {
            const FrameOutcome& frame = (*clip.frames)[i];
            // A clear frame is always "none"; a flagged one keeps the detector's kind.
            const bool knownKind = frame.kind == "positive" || frame.kind == "negative";
            const char* kind = frame.obstacle && knownKind ? frame.kind.c_str() : "none";
            const int length = std::snprintf(tail, sizeof tail, ",%zu,%d,%s,%.3f\n", i, frame.obstacle ? 1 : 0, kind,
                                             frame.ms);
            out += name;
            out.append(tail, static_cast<std::size_t>(std::min<int>(length, sizeof tail - 1)));
        }
    }
    return out;
}

Status writeFramesCsv(const std::string& path, const std::vector<FramesCsvClip>& clips)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) {
        return Status::error(path + ": cannot create: " + std::strerror(errno));
    }
    const std::string text = formatFramesCsv(clips);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) {
        return Status::error(path + ": write failed: " + std::strerror(errno));
    }
    return Status::ok();
}

}  // namespace activelight::eval
