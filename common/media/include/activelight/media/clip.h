// Reading and writing clips as /work/shared/spec/clip-format.md defines them:
// CLIP/video.avi (Motion-JPEG in AVI, constant frame rate), CLIP/labels.csv
// (ground truth, optional) and CLIP/meta.json. Uses FFmpeg's libraries.
#pragma once

#include "activelight/base/status.h"

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace activelight::media {

// meta.json. Unknown keys are preserved in `extraJson` on read and written back.
struct ClipMeta {
    double fps = 5.0;            // frames per second, (0, 120]
    int width = 320;             // pixels
    int height = 240;            // pixels
    int calibrationFrames = 10;  // first N frames: obstacle-free flat ground
    int jpegQuality = 70;        // 1-100 (Axis compression c maps to quality 100 - c)
    int colourLevel = 100;       // 0-100
    std::string scenarioJson = "{}";  // free-form JSON object, informative only
    std::string extraJson = "{}";     // other top-level keys, JSON object
};

// One labels.csv row.
struct LabelRow {
    int frame = 0;
    double tS = 0.0;                 // seconds from clip start
    bool obstacle = false;
    std::string kind = "none";       // none | positive | negative
    std::optional<double> distanceM; // set iff obstacle
};

// Checks every field's range; the error names the meta.json key and range.
Status validateMeta(const ClipMeta& meta);

// Bounds on what the readers accept (bytes).
inline constexpr std::size_t kMaxMetaJsonBytes = 1024 * 1024;
// Deepest nesting of arrays/objects accepted in meta.json.
inline constexpr int kMaxMetaJsonDepth = 64;
inline constexpr std::size_t kMaxLabelsCsvBytes = 32 * 1024 * 1024;  // ~1.5 million rows
inline constexpr std::size_t kMaxLabelsLineBytes = 256;

// Errors name the file, and the key (meta.json) or line (labels.csv).
Expected<ClipMeta> readMeta(const std::string& metaJsonPath);
Status writeMeta(const ClipMeta& meta, const std::string& metaJsonPath);
Expected<std::vector<LabelRow>> readLabels(const std::string& labelsCsvPath);
Status writeLabels(const std::vector<LabelRow>& rows, const std::string& labelsCsvPath);

// The same parsers and writers on text in memory: the readers above are the
// bounded file read followed by parseMeta/parseLabels, the writers
// formatMeta/formatLabels followed by an atomic write. `source` names the
// text in errors (the readers pass the path). Text longer than the readers'
// bounds (kMaxMetaJsonBytes, kMaxLabelsCsvBytes) is rejected.
Expected<ClipMeta> parseMeta(std::string_view text, const std::string& source);
Expected<std::string> formatMeta(const ClipMeta& meta, const std::string& source);
Expected<std::vector<LabelRow>> parseLabels(std::string_view text, const std::string& source);
Expected<std::string> formatLabels(const std::vector<LabelRow>& rows, const std::string& source);

// True when `dir` holds video.avi and meta.json.
bool isClipDir(const std::string& dir);
// Clip folders under `root` (recursive, sorted); `root` itself if it is one.
std::vector<std::string> findClips(const std::string& root);

class ClipReader {
public:
    // Opens CLIP/; reads meta.json and labels.csv (if present) and checks
    // that the video's stream is MJPEG with the meta's size.
    static Expected<std::unique_ptr<ClipReader>> open(const std::string& clipDir);
    virtual ~ClipReader() = default;

    const ClipMeta& meta() const { return meta_; }
    // nullptr when the clip has no labels.csv (live recording).
    const std::vector<LabelRow>* labels() const { return labels_ ? &*labels_ : nullptr; }
    const std::string& dir() const { return dir_; }

    // Next frame as the raw JPEG of the stream. Returns false at the end of
    // the stream; an error for a damaged stream (names file and frame).
    virtual Expected<bool> nextJpeg(std::string& jpeg) = 0;
    // Next frame decoded to BGR 8UC3 (and its JPEG, if `jpeg` is given).
    virtual Expected<bool> next(cv::Mat& bgr, std::string* jpeg = nullptr) = 0;
    // Index of the frame the next call returns.
    virtual int position() const = 0;

protected:
    ClipReader() = default;
    ClipMeta meta_;
    std::optional<std::vector<LabelRow>> labels_;
    std::string dir_;
};

class ClipWriter {
public:
    // Creates CLIP/ (and parents) and writes meta.json at once; video.avi is
    // written as frames arrive and finalised by close(). The writer flushes
    // the container at least once a second so a clip cut off by a crash is
    // readable up to its last flushed second.
    static Expected<std::unique_ptr<ClipWriter>> create(const std::string& clipDir,
                                                       const ClipMeta& meta);
    virtual ~ClipWriter() = default;

    // Appends an already encoded JPEG frame (no re-encoding).
    virtual Status writeJpeg(std::string_view jpeg) = 0;
    // Encodes a BGR frame at meta.jpegQuality and appends it.
    virtual Status write(const cv::Mat& bgr) = 0;
    // Adds a label row for the frame just written; labels.csv is written on close().
    virtual void addLabel(const LabelRow& row) = 0;
    virtual int framesWritten() const = 0;
    // Finalises video.avi (index) and writes labels.csv if any label was added.
    virtual Status close() = 0;

protected:
    ClipWriter() = default;
};

// JPEG helpers (libjpeg through OpenCV's imgcodecs).
Expected<std::string> encodeJpeg(const cv::Mat& image, int quality);
Expected<cv::Mat> decodeJpeg(std::string_view jpeg);

// Image size from a JPEG's SOF header, without decoding; error when the data
// does not start like a JPEG or has no frame header.
Expected<cv::Size> jpegSize(std::string_view jpeg);
// True when the data starts with SOI and ends with EOI (a few padding bytes
// after EOI allowed): a cut-off JPEG fails this.
bool jpegComplete(std::string_view jpeg);

}  // namespace activelight::media
