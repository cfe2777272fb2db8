// JPEG encode/decode through OpenCV and a minimal marker scan for size and completeness.
#include "activelight/media/clip.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <vector>

namespace activelight::media {

namespace {

// Padding some encoders put after EOI (AVI chunks are even-sized).
constexpr std::size_t kMaxBytesAfterEoi = 32;

unsigned byteAt(std::string_view data, std::size_t i)
{
    return static_cast<unsigned char>(data[i]);
}

bool isStartOfFrame(unsigned marker)
{
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC).
    return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

}  // namespace

Expected<std::string> encodeJpeg(const cv::Mat& image, int quality)
{
    if (quality < 1 || quality > 100) {
        return Status::error("JPEG quality " + std::to_string(quality) + " is outside [1, 100]");
    }
    if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
        return Status::error("JPEG encoding needs a non-empty 8-bit grey or BGR image");
    }
    std::vector<uchar> buffer;
    try {
        if (!cv::imencode(".jpg", image, buffer, {cv::IMWRITE_JPEG_QUALITY, quality})) {
            return Status::error("JPEG encoding failed");
        }
    } catch (const cv::Exception& error) {
        return Status::error(std::string("JPEG encoding failed: ") + error.what());
    }
    return std::string(buffer.begin(), buffer.end());
}

Expected<cv::Mat> decodeJpeg(std::string_view jpeg)
{
    if (jpeg.size() < 4 || byteAt(jpeg, 0) != 0xFF || byteAt(jpeg, 1) != 0xD8) {
        return Status::error("data is not a JPEG (no start-of-image marker)");
    }
    // imdecode only reads the buffer; the Mat header does not copy it.
    const cv::Mat raw(1, static_cast<int>(jpeg.size()), CV_8UC1, const_cast<char*>(jpeg.data()));
    cv::Mat image;
    try {
        image = cv::imdecode(raw, cv::IMREAD_COLOR);
    } catch (const cv::Exception& error) {
        return Status::error(std::string("JPEG decoding failed: ") + error.what());
    }
    if (image.empty()) {
        return Status::error("JPEG decoding failed (damaged data)");
    }
    return image;
}

Expected<cv::Size> jpegSize(std::string_view jpeg)
{
    if (jpeg.size() < 4 || byteAt(jpeg, 0) != 0xFF || byteAt(jpeg, 1) != 0xD8) {
        return Status::error("data is not a JPEG (no start-of-image marker)");
    }
    std::size_t pos = 2;
    // Walk the marker segments up to the frame header; each step advances,
    // so the loop ends within the buffer.
    while (pos + 4 <= jpeg.size()) {
        if (byteAt(jpeg, pos) != 0xFF) {
            return Status::error("JPEG marker expected at byte " + std::to_string(pos));
        }
        const unsigned marker = byteAt(jpeg, pos + 1);
        if (marker == 0xFF) {
            ++pos;  // fill byte
            continue;
        }
        const std::size_t length = (byteAt(jpeg, pos + 2) << 8U) | byteAt(jpeg, pos + 3);
        if (length < 2) {
            return Status::error("JPEG segment with invalid length at byte " + std::to_string(pos));
        }
        if (isStartOfFrame(marker)) {
            if (pos + 9 > jpeg.size()) {
                break;
            }
            const int height = static_cast<int>((byteAt(jpeg, pos + 5) << 8U) | byteAt(jpeg, pos + 6));
            const int width = static_cast<int>((byteAt(jpeg, pos + 7) << 8U) | byteAt(jpeg, pos + 8));
            return cv::Size(width, height);
        }
        if (marker == 0xDA || marker == 0xD9) {
            break;  // scan data or end before any frame header
        }
        pos += 2 + length;
    }
    return Status::error("JPEG has no frame header (SOF)");
}

bool jpegComplete(std::string_view jpeg)
{
    if (jpeg.size() < 4 || byteAt(jpeg, 0) != 0xFF || byteAt(jpeg, 1) != 0xD8) {
        return false;
    }
    // In entropy-coded data 0xFF is always followed by 0x00 or a restart
    // marker, so FF D9 near the end can only be the end-of-image marker.
    const std::size_t from = jpeg.size() > kMaxBytesAfterEoi + 2 ? jpeg.size() - kMaxBytesAfterEoi - 2 : 2;
    for (std::size_t i = jpeg.size() - 2;; --i) {
        if (byteAt(jpeg, i) == 0xFF && byteAt(jpeg, i + 1) == 0xD9) {
            return true;
        }
        if (i == from) {
            return false;
        }
    }
}

}  // namespace activelight::media
