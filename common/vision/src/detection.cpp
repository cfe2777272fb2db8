// Spelling of obstacle kinds shared by labels.csv, the eval CSV and logs.
#include "activelight/vision/detection.h"

namespace activelight::vision {

const char* toString(ObstacleKind kind)
{
    switch (kind) {
    case ObstacleKind::Positive:
        return "positive";
    case ObstacleKind::Negative:
        return "negative";
    case ObstacleKind::None:
        break;
    }
    return "none";
}

std::optional<ObstacleKind> obstacleKindFromString(const std::string& text)
{
    if (text == "none") {
        return ObstacleKind::None;
    }
    if (text == "positive") {
        return ObstacleKind::Positive;
    }
    if (text == "negative") {
        return ObstacleKind::Negative;
    }
    return std::nullopt;
}

}  // namespace activelight::vision
