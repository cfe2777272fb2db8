// Shared fixtures for the clip I/O tests: temporary folders and synthetic frames.
#pragma once

#include "activelight/media/clip.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace activelight::media::testing {

// A fresh folder under the system temp dir, removed with its contents.
class TempDir {
public:
    TempDir()
    {
        std::string pattern = (std::filesystem::temp_directory_path() / "activelight-media-XXXXXX").string();
        if (mkdtemp(pattern.data()) == nullptr) {
            throw std::runtime_error("cannot create a temporary folder");
        }
        path_ = pattern;
    }
    ~TempDir()
    {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::string sub(const std::string& name) const { return (path_ / name).string(); }

private:
    std::filesystem::path path_;
};

// Frame i: grey level 20 + 10 * i over the whole image (recoverable after
// JPEG compression to within a few levels) and a white square that moves.
inline cv::Mat syntheticFrame(int i, int width = 320, int height = 240)
{
    cv::Mat frame(height, width, CV_8UC3, cv::Scalar::all(20 + 10 * (i % 20)));
    cv::rectangle(frame, cv::Rect((i * 7) % (width - 20), height / 2, 16, 16), cv::Scalar(255, 255, 255), cv::FILLED);
    return frame;
}

// The grey level of frame i as syntheticFrame drew it, read from the corner.
inline int frameIndexFromImage(const cv::Mat& image)
{
    const cv::Scalar mean = cv::mean(image(cv::Rect(0, 0, 16, 16)));
    return static_cast<int>(std::lround((mean[0] - 20.0) / 10.0));
}

inline std::string readFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void writeFile(const std::string& path, const std::string& text)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
}

inline LabelRow labelFor(int frame, double fps, bool obstacle)
{
    LabelRow row;
    row.frame = frame;
    row.tS = frame / fps;
    row.obstacle = obstacle;
    row.kind = obstacle ? "positive" : "none";
    if (obstacle) {
        row.distanceM = 2.5 - 0.01 * frame;
    }
    return row;
}

// Writes a clip of `frames` synthetic frames; labels when `withLabels`.
inline void writeSyntheticClip(const std::string& dir, int frames, bool withLabels = true, ClipMeta meta = {})
{
    auto writer = ClipWriter::create(dir, meta);
    ASSERT_TRUE(writer.hasValue()) << writer.error();
    for (int i = 0; i < frames; ++i) {
        const Status status = (*writer)->write(syntheticFrame(i, meta.width, meta.height));
        ASSERT_TRUE(status.isOk()) << status.message();
        if (withLabels) {
            (*writer)->addLabel(labelFor(i, meta.fps, i >= frames / 2));
        }
    }
    const Status closed = (*writer)->close();
    ASSERT_TRUE(closed.isOk()) << closed.message();
}

}  // namespace activelight::media::testing
