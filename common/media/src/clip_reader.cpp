// ClipReader: libavformat AVI demuxing of the MJPEG stream, frame checks
// (size, completeness, count against labels.csv) and JPEG decoding.
#include "activelight/media/clip.h"

#include "ffmpeg_util.h"

#include <cmath>
#include <filesystem>

namespace activelight::media {

namespace {

namespace fs = std::filesystem;

class FfmpegClipReader final : public ClipReader {
public:
    ~FfmpegClipReader() override { avformat_close_input(&context_); }
    FfmpegClipReader() = default;
    FfmpegClipReader(const FfmpegClipReader&) = delete;
    FfmpegClipReader& operator=(const FfmpegClipReader&) = delete;

    Status open(const std::string& dir);
    Expected<bool> nextJpeg(std::string& jpeg) override;
    Expected<bool> next(cv::Mat& bgr, std::string* jpeg) override;
    int position() const override { return position_; }

private:
    Status openVideo();
    Status checkFrameCount() const;
    Expected<bool> endOfStream();
    std::string frameWhere() const { return videoPath_ + ": frame " + std::to_string(position_) + ": "; }

    std::string videoPath_;
    std::string labelsPath_;
    AVFormatContext* context_ = nullptr;
    int streamIndex_ = -1;
    std::int64_t announcedFrames_ = 0;  // from the AVI header; 0 when unknown (unfinished file)
    std::size_t maxPacketBytes_ = 0;
    PacketPtr packet_{av_packet_alloc()};
    int position_ = 0;
    bool finished_ = false;
};

std::string withoutTrailingSlashes(std::string dir)
{
    while (dir.size() > 1 && dir.back() == '/') {
        dir.pop_back();
    }
    return dir;
}

Status FfmpegClipReader::open(const std::string& dir)
{
    dir_ = withoutTrailingSlashes(dir);
    if (!fs::is_directory(dir_)) {
        return Status::error(dir_ + ": clip folder not found");
    }
    auto meta = readMeta((fs::path(dir_) / "meta.json").string());
    if (!meta) {
        return meta.status();
    }
    meta_ = *meta;
    labelsPath_ = (fs::path(dir_) / "labels.csv").string();
    std::error_code ec;
    if (fs::exists(labelsPath_, ec)) {
        auto labels = readLabels(labelsPath_);
        if (!labels) {
            return labels.status();
        }
        labels_ = std::move(*labels);
    }
    videoPath_ = (fs::path(dir_) / "video.avi").string();
    if (Status status = openVideo(); !status) {
        return status;
    }
    return checkFrameCount();
}

Status FfmpegClipReader::openVideo()
{
    if (!fs::is_regular_file(videoPath_)) {
        return Status::error(videoPath_ + ": file not found");
    }
    if (!packet_) {
        return Status::error(videoPath_ + ": out of memory");
    }
    const AVInputFormat* avi = av_find_input_format("avi");
    int rc = avformat_open_input(&context_, videoPath_.c_str(), avi, nullptr);
    if (rc < 0) {
        return Status::error(videoPath_ + ": not a readable AVI file: " + ffmpegError(rc));
    }
    for (unsigned i = 0; i < context_->nb_streams; ++i) {
        if (context_->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO) {
            streamIndex_ = static_cast<int>(i);
            break;
        }
    }
    if (streamIndex_ < 0) {
        return Status::error(videoPath_ + ": no video stream");
    }
    const AVStream* stream = context_->streams[streamIndex_];
    const AVCodecParameters* par = stream->codecpar;
    if (par->codec_id != AV_CODEC_ID_MJPEG) {
        return Status::error(videoPath_ + ": video stream is " + avcodec_get_name(par->codec_id) +
                             ", expected mjpeg (Motion-JPEG)");
    }
    if (par->width != meta_.width || par->height != meta_.height) {
        return Status::error(videoPath_ + ": video is " + std::to_string(par->width) + "x" +
                             std::to_string(par->height) + " but meta.json says " + std::to_string(meta_.width) +
                             "x" + std::to_string(meta_.height));
    }
    announcedFrames_ = stream->nb_frames;
    // A JPEG larger than 4 bytes per pixel (plus headers) is not a camera frame.
    maxPacketBytes_ = static_cast<std::size_t>(meta_.width) * static_cast<std::size_t>(meta_.height) * 4 + 65536;
    return Status::ok();
}

Status FfmpegClipReader::checkFrameCount() const
{
    if (labels_ && announcedFrames_ > 0 && static_cast<std::int64_t>(labels_->size()) != announcedFrames_) {
        return Status::error(labelsPath_ + ": has " + std::to_string(labels_->size()) + " rows but " + videoPath_ +
                             " has " + std::to_string(announcedFrames_) + " frames");
    }
    return Status::ok();
}

Expected<bool> FfmpegClipReader::endOfStream()
{
    finished_ = true;
    if (announcedFrames_ > 0 && position_ < announcedFrames_) {
        return Status::error(videoPath_ + ": truncated: the stream ends after " + std::to_string(position_) +
                             " of the " + std::to_string(announcedFrames_) + " frames its header announces");
    }
    if (labels_ && static_cast<std::size_t>(position_) != labels_->size()) {
        return Status::error(videoPath_ + ": ends after " + std::to_string(position_) + " frames but " +
                             labelsPath_ + " has " + std::to_string(labels_->size()) + " rows");
    }
    return false;
}

Expected<bool> FfmpegClipReader::nextJpeg(std::string& jpeg)
{
    if (finished_) {
        return false;
    }
    while (true) {
        const int rc = av_read_frame(context_, packet_.get());
        if (rc == AVERROR_EOF) {
            return endOfStream();
        }
        if (rc < 0) {
            finished_ = true;
            return Status::error(frameWhere() + "cannot read: " + ffmpegError(rc));
        }
        AVPacket* packet = packet_.get();
        if (packet->stream_index != streamIndex_) {
            av_packet_unref(packet);
            continue;
        }
        const auto size = static_cast<std::size_t>(packet->size);
        if (size > maxPacketBytes_) {
            av_packet_unref(packet);
            finished_ = true;
            return Status::error(frameWhere() + std::to_string(size) + " bytes is too large for a " +
                                 std::to_string(meta_.width) + "x" + std::to_string(meta_.height) + " JPEG");
        }
        jpeg.assign(reinterpret_cast<const char*>(packet->data), size);
        const bool corrupt = (packet->flags & AV_PKT_FLAG_CORRUPT) != 0;
        av_packet_unref(packet);
        if (corrupt || !jpegComplete(jpeg)) {
            finished_ = true;
            return Status::error(frameWhere() + "truncated or damaged JPEG (" + std::to_string(size) +
                                 " bytes, no end-of-image marker)");
        }
        if (labels_ && static_cast<std::size_t>(position_) >= labels_->size()) {
            finished_ = true;
            return Status::error(frameWhere() + "the video has more frames than the " +
                                 std::to_string(labels_->size()) + " rows of " + labelsPath_);
        }
        ++position_;
        return true;
    }
}

Expected<bool> FfmpegClipReader::next(cv::Mat& bgr, std::string* jpeg)
{
    std::string local;
    std::string& data = jpeg != nullptr ? *jpeg : local;
    auto more = nextJpeg(data);
    if (!more || !*more) {
        return more;
    }
    auto image = decodeJpeg(data);
    if (!image) {
        return Status::error(videoPath_ + ": frame " + std::to_string(position_ - 1) + ": " + image.error());
    }
    if (image->cols != meta_.width || image->rows != meta_.height) {
        return Status::error(videoPath_ + ": frame " + std::to_string(position_ - 1) + " is " +
                             std::to_string(image->cols) + "x" + std::to_string(image->rows) +
                             " but meta.json says " + std::to_string(meta_.width) + "x" + std::to_string(meta_.height));
    }
    bgr = std::move(*image);
    return true;
}

}  // namespace

Expected<std::unique_ptr<ClipReader>> ClipReader::open(const std::string& clipDir)
{
    auto reader = std::make_unique<FfmpegClipReader>();
    if (Status status = reader->open(clipDir); !status) {
        return status;
    }
    return std::unique_ptr<ClipReader>(std::move(reader));
}

}  // namespace activelight::media
