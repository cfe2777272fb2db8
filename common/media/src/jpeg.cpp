// JPEG encode/decode through libjpeg(-turbo) directly, and a minimal marker
// scan for size and completeness. libjpeg rather than OpenCV's imgcodecs: the
// latter drags some eighty image-format libraries (GDAL, DICOM, PDF, EXR, ...)
// into every process that links the clip library, the rover agent included.
#include "activelight/media/clip.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <jpeglib.h>
#include <jerror.h>

namespace activelight::media {

namespace {

// Padding some encoders put after EOI (AVI chunks are even-sized).
constexpr std::size_t kMaxBytesAfterEoi = 32;
// Larger images are refused before any pixel memory is allocated.
constexpr unsigned kMaxJpegSide = 16384;
constexpr unsigned long long kMaxJpegPixels = 64ULL * 1024 * 1024;

unsigned byteAt(std::string_view data, std::size_t i)
{
    return static_cast<unsigned char>(data[i]);
}

bool isStartOfFrame(unsigned marker)
{
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC).
    return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// libjpeg reports fatal errors through error_exit, which must not return:
// it jumps back to the setjmp of the call in progress. The functions that
// call setjmp hold only trivially destructible locals, so the jump skips no
// destructor; C++ objects live in their callers.
struct JpegError {
    jpeg_error_mgr pub;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void onJpegError(j_common_ptr cinfo)
{
    auto* err = reinterpret_cast<JpegError*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, err->message);
    std::longjmp(err->jump, 1);
}

// Warnings (e.g. premature end of data) are not printed; the image decodes as far as it goes.
void onJpegMessage(j_common_ptr) {}

void initError(JpegError& err)
{
    jpeg_std_error(&err.pub);
    err.pub.error_exit = &onJpegError;
    err.pub.output_message = &onJpegMessage;
    err.message[0] = '\0';
}

// Destination manager growing a malloc'd buffer (freed by the caller).
struct GrowingDestination {
    jpeg_destination_mgr pub;
    unsigned char* data;
    std::size_t capacity;
};

void destinationInit(j_compress_ptr) {}

boolean destinationGrow(j_compress_ptr cinfo)
{
    auto* dest = reinterpret_cast<GrowingDestination*>(cinfo->dest);
    const std::size_t grown = dest->capacity * 2;
    auto* bigger = static_cast<unsigned char*>(std::realloc(dest->data, grown));
    if (bigger == nullptr) {
        ERREXIT1(cinfo, JERR_OUT_OF_MEMORY, 10);
    }
    dest->data = bigger;
    dest->pub.next_output_byte = bigger + dest->capacity;
    dest->pub.free_in_buffer = grown - dest->capacity;
    dest->capacity = grown;
    return TRUE;
}

void destinationTerm(j_compress_ptr) {}

// Encodes into dest; false with err.message set on failure.
bool compressInto(const cv::Mat& image, int quality, GrowingDestination& dest, JpegError& err)
{
    jpeg_compress_struct cinfo;
    cinfo.err = &err.pub;
    if (setjmp(err.jump) != 0) {
        jpeg_destroy_compress(&cinfo);
        return false;
    }
    jpeg_create_compress(&cinfo);
    cinfo.dest = &dest.pub;
    cinfo.image_width = static_cast<JDIMENSION>(image.cols);
    cinfo.image_height = static_cast<JDIMENSION>(image.rows);
    cinfo.input_components = image.channels();
    cinfo.in_color_space = image.channels() == 3 ? JCS_EXT_BGR : JCS_GRAYSCALE;
    jpeg_set_defaults(&cinfo);  // baseline, 4:2:0 chroma, Huffman tables of the standard
    jpeg_set_quality(&cinfo, quality, TRUE);
    jpeg_start_compress(&cinfo, TRUE);
    while (cinfo.next_scanline < cinfo.image_height) {
        JSAMPROW row = const_cast<JSAMPROW>(image.ptr<unsigned char>(static_cast<int>(cinfo.next_scanline)));
        jpeg_write_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    return true;
}

// Reads the header of `jpeg` into cinfo (created here) and prepares BGR output.
bool readHeader(jpeg_decompress_struct& cinfo, std::string_view jpeg, JpegError& err)
{
    cinfo.err = &err.pub;
    if (setjmp(err.jump) != 0) {
        jpeg_destroy_decompress(&cinfo);
        return false;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(jpeg.data()),
                 static_cast<unsigned long>(jpeg.size()));
    jpeg_read_header(&cinfo, TRUE);
    cinfo.out_color_space = JCS_EXT_BGR;  // grey and YCbCr sources convert; CMYK is refused below
    return true;
}

// Decodes into the rows of `out` (already sized) and destroys cinfo.
bool decodeInto(jpeg_decompress_struct& cinfo, unsigned char* out, std::size_t step, JpegError& err)
{
    if (setjmp(err.jump) != 0) {
        jpeg_destroy_decompress(&cinfo);
        return false;
    }
    jpeg_start_decompress(&cinfo);
    while (cinfo.output_scanline < cinfo.output_height) {
        JSAMPROW row = out + static_cast<std::size_t>(cinfo.output_scanline) * step;
        jpeg_read_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return true;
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
    JpegError err;
    initError(err);
    GrowingDestination dest{};
    dest.capacity = std::max<std::size_t>(4096, image.total() * image.elemSize() / 4);
    dest.data = static_cast<unsigned char*>(std::malloc(dest.capacity));
    if (dest.data == nullptr) {
        return Status::error("JPEG encoding failed: out of memory");
    }
    dest.pub.init_destination = &destinationInit;
    dest.pub.empty_output_buffer = &destinationGrow;
    dest.pub.term_destination = &destinationTerm;
    dest.pub.next_output_byte = dest.data;
    dest.pub.free_in_buffer = dest.capacity;
    const bool ok = compressInto(image, quality, dest, err);
    std::string out;
    if (ok) {
        out.assign(reinterpret_cast<const char*>(dest.data), dest.capacity - dest.pub.free_in_buffer);
    }
    std::free(dest.data);
    if (!ok) {
        return Status::error(std::string("JPEG encoding failed: ") + err.message);
    }
    return out;
}

Expected<cv::Mat> decodeJpeg(std::string_view jpeg)
{
    if (jpeg.size() < 4 || byteAt(jpeg, 0) != 0xFF || byteAt(jpeg, 1) != 0xD8) {
        return Status::error("data is not a JPEG (no start-of-image marker)");
    }
    JpegError err;
    initError(err);
    jpeg_decompress_struct cinfo;
    if (!readHeader(cinfo, jpeg, err)) {
        return Status::error(std::string("JPEG decoding failed: ") + err.message);
    }
    const unsigned w = cinfo.image_width;
    const unsigned h = cinfo.image_height;
    if (w == 0 || h == 0 || w > kMaxJpegSide || h > kMaxJpegSide ||
        static_cast<unsigned long long>(w) * h > kMaxJpegPixels) {
        jpeg_destroy_decompress(&cinfo);
        return Status::error("JPEG of " + std::to_string(w) + "x" + std::to_string(h) +
                             " refused: at most " + std::to_string(kMaxJpegSide) + " pixels a side");
    }
    cv::Mat image(static_cast<int>(h), static_cast<int>(w), CV_8UC3);
    if (!decodeInto(cinfo, image.data, image.step, err)) {
        return Status::error(std::string("JPEG decoding failed: ") + err.message);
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
