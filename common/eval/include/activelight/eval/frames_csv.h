// The per-frame CSV other tools score: header `clip,frame,obstacle,kind,ms`,
// one row per frame of every clip, in clip then frame order.
#pragma once

#include "activelight/base/status.h"
#include "activelight/eval/scoring.h"

#include <string>
#include <vector>

namespace activelight::eval {

inline constexpr const char* kFramesCsvHeader = "clip,frame,obstacle,kind,ms";

// The clip column: the clip folder's base name, trailing slashes ignored
// ("runs/box_front/" -> "box_front").
std::string clipName(const std::string& clipDir);

// The file for one method when several are written: the method name joined
// with '_' before the extension of the file name ("out.csv" + "camshift" ->
// "out_camshift.csv", "res/out" -> "res/out_camshift", "a.b/out.csv" ->
// "a.b/out_camshift.csv").
std::string perMethodPath(const std::string& path, const std::string& method);

struct FramesCsvClip {
    std::string clip;  // clipName() of the folder
    const std::vector<FrameOutcome>* frames = nullptr;
};

// CSV text: the header, then `clip,frame,obstacle(0/1),kind,ms(3 decimals)`.
// A clip name containing a comma, quote or newline is quoted (RFC 4180).
std::string formatFramesCsv(const std::vector<FramesCsvClip>& clips);
Status writeFramesCsv(const std::string& path, const std::vector<FramesCsvClip>& clips);

}  // namespace activelight::eval
