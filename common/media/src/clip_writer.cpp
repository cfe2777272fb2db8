// ClipWriter: already-encoded JPEG frames muxed into MJPEG-in-AVI without
// re-encoding, meta.json at creation and labels.csv on close.
#include "activelight/media/clip.h"

#include "ffmpeg_util.h"

#include <filesystem>
#include <system_error>

namespace activelight::media {

namespace {

namespace fs = std::filesystem;

class FfmpegClipWriter final : public ClipWriter {
public:
    FfmpegClipWriter(std::string dir, ClipMeta meta) : dir_(std::move(dir)), meta_(std::move(meta)) {}
    ~FfmpegClipWriter() override
    {
        if (context_ != nullptr) {
            // Finalising here keeps the clip readable when an owner forgets
            // close(); its errors have nowhere to go.
            (void)close();
        }
    }
    FfmpegClipWriter(const FfmpegClipWriter&) = delete;
    FfmpegClipWriter& operator=(const FfmpegClipWriter&) = delete;

    Status open();
    Status writeJpeg(std::string_view jpeg) override;
    Status write(const cv::Mat& bgr) override;
    void addLabel(const LabelRow& row) override { labels_.push_back(row); }
    int framesWritten() const override { return frames_; }
    Status close() override;

private:
    std::string videoPath() const { return (fs::path(dir_) / "video.avi").string(); }

    std::string dir_;
    ClipMeta meta_;
    AVFormatContext* context_ = nullptr;
    AVStream* stream_ = nullptr;
    AVRational frameTimeBase_{1, 5};
    PacketPtr packet_{av_packet_alloc()};
    bool headerWritten_ = false;  // av_write_trailer is only valid after the header
    int frames_ = 0;
    std::vector<LabelRow> labels_;
};

Status FfmpegClipWriter::open()
{
    const std::string path = videoPath();
    int rc = avformat_alloc_output_context2(&context_, nullptr, "avi", path.c_str());
    if (rc < 0 || context_ == nullptr) {
        return Status::error(path + ": cannot create AVI muxer: " + ffmpegError(rc));
    }
    stream_ = avformat_new_stream(context_, nullptr);
    if (stream_ == nullptr || !packet_) {
        return Status::error(path + ": out of memory creating the video stream");
    }
    // Constant frame rate: one tick of 1/fps per frame (fractional rates kept exact).
    const AVRational rate = av_d2q(meta_.fps, 1001000);
    frameTimeBase_ = av_inv_q(rate);
    stream_->time_base = frameTimeBase_;
    stream_->avg_frame_rate = rate;
    stream_->r_frame_rate = rate;
    AVCodecParameters* par = stream_->codecpar;
    par->codec_type = AVMEDIA_TYPE_VIDEO;
    par->codec_id = AV_CODEC_ID_MJPEG;
    par->width = meta_.width;
    par->height = meta_.height;
    par->format = AV_PIX_FMT_YUVJ420P;
    rc = avio_open(&context_->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (rc < 0) {
        return Status::error(path + ": cannot open for writing: " + ffmpegError(rc));
    }
    rc = avformat_write_header(context_, nullptr);
    if (rc < 0) {
        return Status::error(path + ": cannot write the AVI header: " + ffmpegError(rc));
    }
    headerWritten_ = true;
    avio_flush(context_->pb);
    return Status::ok();
}

Status FfmpegClipWriter::writeJpeg(std::string_view jpeg)
{
    const std::string path = videoPath();
    if (!headerWritten_ || context_ == nullptr) {
        return Status::error(path + ": writer is closed");
    }
    auto size = jpegSize(jpeg);
    if (!size) {
        return Status::error(path + ": frame " + std::to_string(frames_) + ": " + size.error());
    }
    if (size->width != meta_.width || size->height != meta_.height) {
        return Status::error(path + ": frame " + std::to_string(frames_) + " is " + std::to_string(size->width) +
                             "x" + std::to_string(size->height) + ", the clip is " + std::to_string(meta_.width) +
                             "x" + std::to_string(meta_.height));
    }
    if (!jpegComplete(jpeg)) {
        return Status::error(path + ": frame " + std::to_string(frames_) + ": JPEG has no end-of-image marker");
    }
    AVPacket* packet = packet_.get();
    int rc = av_new_packet(packet, static_cast<int>(jpeg.size()));
    if (rc < 0) {
        return Status::error(path + ": out of memory for frame " + std::to_string(frames_));
    }
    std::copy(jpeg.begin(), jpeg.end(), reinterpret_cast<char*>(packet->data));
    packet->stream_index = stream_->index;
    packet->pts = frames_;
    packet->dts = frames_;
    packet->duration = 1;
    packet->flags |= AV_PKT_FLAG_KEY;
    av_packet_rescale_ts(packet, frameTimeBase_, stream_->time_base);
    rc = av_write_frame(context_, packet);
    av_packet_unref(packet);
    if (rc < 0) {
        return Status::error(path + ": cannot write frame " + std::to_string(frames_) + ": " + ffmpegError(rc));
    }
    ++frames_;
    // Every frame reaches the file at once (the contract asks for at least
    // once a second): a recording cut by a crash or power loss keeps all
    // frames written before it. One write() per frame is cheap at camera rates.
    avio_flush(context_->pb);
    if (context_->pb->error < 0) {
        return Status::error(path + ": write error after frame " + std::to_string(frames_ - 1) + ": " +
                             ffmpegError(context_->pb->error));
    }
    return Status::ok();
}

Status FfmpegClipWriter::write(const cv::Mat& bgr)
{
    if (bgr.cols != meta_.width || bgr.rows != meta_.height || bgr.type() != CV_8UC3) {
        return Status::error(videoPath() + ": frame " + std::to_string(frames_) + " must be " +
                             std::to_string(meta_.width) + "x" + std::to_string(meta_.height) + " BGR 8UC3");
    }
    auto jpeg = encodeJpeg(bgr, meta_.jpegQuality);
    if (!jpeg) {
        return Status::error(videoPath() + ": frame " + std::to_string(frames_) + ": " + jpeg.error());
    }
    return writeJpeg(*jpeg);
}

Status FfmpegClipWriter::close()
{
    if (context_ == nullptr) {
        return Status::ok();
    }
    const std::string path = videoPath();
    Status result = Status::ok();
    if (headerWritten_) {
        if (const int rc = av_write_trailer(context_); rc < 0) {
            result = Status::error(path + ": cannot finalise the AVI index: " + ffmpegError(rc));
        }
    }
    if (context_->pb != nullptr) {
        avio_closep(&context_->pb);
    }
    avformat_free_context(context_);
    context_ = nullptr;
    stream_ = nullptr;
    if (!labels_.empty() && result) {
        if (static_cast<int>(labels_.size()) != frames_) {
            return Status::error((fs::path(dir_) / "labels.csv").string() + ": " + std::to_string(labels_.size()) +
                                 " label rows for " + std::to_string(frames_) + " frames");
        }
        result = writeLabels(labels_, (fs::path(dir_) / "labels.csv").string());
    }
    return result;
}

}  // namespace

Expected<std::unique_ptr<ClipWriter>> ClipWriter::create(const std::string& clipDir, const ClipMeta& meta)
{
    const std::string metaPath = (fs::path(clipDir) / "meta.json").string();
    if (Status status = validateMeta(meta); !status) {
        return Status::error(metaPath + ": " + status.message());
    }
    std::error_code ec;
    fs::create_directories(clipDir, ec);
    if (ec) {
        return Status::error(clipDir + ": cannot create the clip folder: " + ec.message());
    }
    if (Status status = writeMeta(meta, metaPath); !status) {
        return status;
    }
    auto writer = std::make_unique<FfmpegClipWriter>(clipDir, meta);
    if (Status status = writer->open(); !status) {
        return status;
    }
    return std::unique_ptr<ClipWriter>(std::move(writer));
}

}  // namespace activelight::media
