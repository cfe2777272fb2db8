// The capture thread, URL helpers and the FFmpeg frame source (HTTP MJPEG,
// video files, V4L2).
#include "activelight/agent/capture.h"

#include "capture_sources.h"

#include <spdlog/spdlog.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <thread>

namespace activelight::agent {

std::int64_t steadyNowUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

std::int64_t systemNowUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string redactCredentials(const std::string& url)
{
    const auto scheme = url.find("://");
    if (scheme == std::string::npos) {
        return url;
    }
    const auto hostEnd = url.find('/', scheme + 3);
    const auto at = url.rfind('@', hostEnd == std::string::npos ? url.size() : hostEnd);
    if (at == std::string::npos || at < scheme) {
        return url;
    }
    return url.substr(0, scheme + 3) + "***@" + url.substr(at + 1);
}

std::string withVapixQuery(const std::string& url, const CameraSettings& s)
{
    if (url.find("axis-cgi/mjpg/video.cgi") == std::string::npos) {
        return url;
    }
    const std::string base = url.substr(0, url.find('?'));
    return base + "?resolution=" + std::to_string(s.width) + "x" + std::to_string(s.height) +
           "&fps=" + std::to_string(static_cast<int>(std::lround(s.fps))) +
           "&compression=" + std::to_string(s.compression) + "&color=" +
           std::to_string(s.colourLevel > 0 ? 1 : 0) + "&colorlevel=" + std::to_string(s.colourLevel);
}

namespace {

bool isHttpSource(const std::string& source)
{
    return source.rfind("http://", 0) == 0 || source.rfind("https://", 0) == 0;
}

bool isV4l2Source(const std::string& source) { return source.rfind("/dev/video", 0) == 0; }

// "15" or "7.5": FFmpeg's video_rate parser takes either.
std::string rateText(double fps)
{
    if (std::abs(fps - std::round(fps)) < 1e-9) {
        return std::to_string(static_cast<long long>(std::llround(fps)));
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", fps);
    return buf;
}

}  // namespace

FfmpegInput ffmpegInput(const CameraConfig& config, const CameraSettings& settings)
{
    FfmpegInput in;
    // Low latency: no demuxer buffering, minimal probing.
    in.options = {{"fflags", "nobuffer"}, {"probesize", "32768"}, {"analyzeduration", "0"}};
    if (isHttpSource(config.source)) {
        in.format = "mpjpeg";
        in.options.emplace_back("rw_timeout", std::to_string(config.readTimeoutMs * 1000LL));
        // No auth_type: the first request goes without credentials and the
        // camera's 401 challenge decides between Basic and Digest. Forcing
        // Basic would send the password in clear and never answer a Digest
        // challenge (FFmpeg only retries a 401 after an unauthenticated try).
    } else if (isV4l2Source(config.source)) {
        in.format = "video4linux2";
        in.options.emplace_back("video_size", std::to_string(settings.width) + "x" + std::to_string(settings.height));
        in.options.emplace_back("framerate", rateText(settings.fps));
        in.options.emplace_back("input_format", "mjpeg");
    }
    return in;
}

namespace {

std::string avError(int code)
{
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, buf, sizeof buf);
    return buf;
}

// HTTP MJPEG, video files and V4L2 through libavformat/libavcodec.
class FfmpegSource final : public FrameSource {
public:
    explicit FfmpegSource(const CameraConfig& config) : config_(config)
    {
        settings_ = {config.width, config.height, config.fps, config.compression, config.colourLevel};
        isHttp_ = isHttpSource(config.source);
        isV4l2_ = isV4l2Source(config.source);
        isFile_ = !isHttp_ && !isV4l2_ && config.source.find("://") == std::string::npos;
    }
    ~FfmpegSource() override
    {
        close();
        av_packet_free(&packet_);
    }

    std::string describe() const override { return redactCredentials(url()); }

    Status applySettings(const CameraSettings& settings) override
    {
        if (isFile_) {
            return Status::error("camera settings cannot be changed for a video file");
        }
        settings_ = settings;
        return Status::ok();
    }

    void interrupt() override
    {
        interrupted_ = true;
        waker_.interrupt();
    }
    bool supportsSettings() const override { return !isFile_; }

    Status open() override
    {
        close();
        interrupted_ = false;
        waker_.reset();
        deadlineUs_ = steadyNowUs() + config_.openTimeoutMs * 1000LL;
        FfmpegInput input = ffmpegInput(config_, settings_);
        int rc = openInput(input);
        if (rc < 0 && isV4l2_ && rc != AVERROR(ENOENT) && rc != AVERROR_EXIT) {
            // The device may not offer MJPEG: take its raw format at the same size and rate.
            std::erase_if(input.options, [](const auto& o) { return o.first == "input_format"; });
            rc = openInput(input);
        }
        if (rc < 0) {
            return Status::error("cannot open '" + describe() + "': " + avError(rc) + openHint(rc));
        }
        return openStream();
    }

    Expected<bool> read(CapturedFrame& frame) override
    {
        if (packet_ == nullptr && (packet_ = av_packet_alloc()) == nullptr) {
            return Status::error("reading '" + describe() + "': out of memory");
        }
        AVPacket* packet = packet_;
        while (true) {
            deadlineUs_ = steadyNowUs() + config_.readTimeoutMs * 1000LL;
            const int rc = av_read_frame(format_, packet);
            if (rc == AVERROR_EOF && isFile_) {
                if (!config_.loop) {
                    return false;
                }
                av_seek_frame(format_, stream_, 0, AVSEEK_FLAG_BACKWARD);
                paceStartUs_ = 0;
                continue;
            }
            if (rc < 0) {
                return Status::error("reading '" + describe() + "': " +
                                     (steadyNowUs() > deadlineUs_ ? std::string("timed out") : avError(rc)));
            }
            if (packet->stream_index != stream_) {
                av_packet_unref(packet);
                continue;
            }
            const bool ok = takePacket(packet, frame);
            const double ptsS = packet->pts == AV_NOPTS_VALUE
                                    ? -1.0
                                    : static_cast<double>(packet->pts) * av_q2d(format_->streams[stream_]->time_base);
            av_packet_unref(packet);
            if (!ok) {
                continue;  // decoder needs more data, or a damaged frame
            }
            if (isFile_ && !config_.asFastAsPossible) {
                pace(ptsS);
            }
            return true;
        }
    }

    void close() override
    {
        if (sws_ != nullptr) {
            sws_freeContext(sws_);
            sws_ = nullptr;
        }
        if (decoder_ != nullptr) {
            avcodec_free_context(&decoder_);
        }
        if (decoded_ != nullptr) {
            av_frame_free(&decoded_);
        }
        if (format_ != nullptr) {
            avformat_close_input(&format_);
        }
        paceStartUs_ = 0;
    }

private:
    // avformat_open_input with the interrupt callback; format_ is null on failure.
    int openInput(const FfmpegInput& input)
    {
        format_ = avformat_alloc_context();
        if (format_ == nullptr) {
            return AVERROR(ENOMEM);
        }
        format_->interrupt_callback = {&FfmpegSource::onInterrupt, this};
        AVDictionary* options = nullptr;
        for (const auto& [key, value] : input.options) {
            av_dict_set(&options, key.c_str(), value.c_str(), 0);
        }
        const AVInputFormat* format = input.format.empty() ? nullptr : av_find_input_format(input.format.c_str());
        const int rc = avformat_open_input(&format_, url().c_str(), format, &options);
        av_dict_free(&options);
        if (rc < 0) {
            format_ = nullptr;  // freed by avformat_open_input on failure
        }
        return rc;
    }

    // What the operator should check, for the errors that have one answer.
    std::string openHint(int rc) const
    {
        if (rc == AVERROR_HTTP_UNAUTHORIZED || rc == AVERROR_HTTP_FORBIDDEN) {
            return " (the camera refused the credentials: check user and password in camera.source, "
                   "http://USER:PASSWORD@HOST/...)";
        }
        if (isV4l2_ && rc == AVERROR(ENOENT)) {
            return " (no such video device: is the camera plugged in?)";
        }
        if (rc == AVERROR_EXIT && steadyNowUs() > deadlineUs_) {
            return " (no answer within camera.open_timeout_ms = " + std::to_string(config_.openTimeoutMs) + ")";
        }
        return {};
    }

    std::string url() const
    {
        return isHttp_ && config_.vapixQuery ? withVapixQuery(config_.source, settings_) : config_.source;
    }

    static int onInterrupt(void* opaque)
    {
        auto* self = static_cast<FfmpegSource*>(opaque);
        return self->interrupted_.load() || steadyNowUs() > self->deadlineUs_ ? 1 : 0;
    }

    Status openStream()
    {
        if (const int rc = avformat_find_stream_info(format_, nullptr); rc < 0) {
            return Status::error("no stream info in '" + describe() + "': " + avError(rc));
        }
        stream_ = av_find_best_stream(format_, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
        if (stream_ < 0) {
            return Status::error("'" + describe() + "' has no video stream");
        }
        const AVCodecParameters* par = format_->streams[stream_]->codecpar;
        passthrough_ = par->codec_id == AV_CODEC_ID_MJPEG;
        if (passthrough_) {
            return Status::ok();
        }
        const AVCodec* codec = avcodec_find_decoder(par->codec_id);
        if (codec == nullptr) {
            return Status::error("no decoder for the video codec of '" + describe() + "'");
        }
        decoder_ = avcodec_alloc_context3(codec);
        avcodec_parameters_to_context(decoder_, par);
        decoder_->flags |= AV_CODEC_FLAG_LOW_DELAY;
        if (const int rc = avcodec_open2(decoder_, codec, nullptr); rc < 0) {
            return Status::error("cannot open decoder: " + avError(rc));
        }
        decoded_ = av_frame_alloc();
        return Status::ok();
    }

    bool takePacket(const AVPacket* packet, CapturedFrame& frame)
    {
        if (passthrough_) {
            frame.jpeg.assign(reinterpret_cast<const char*>(packet->data), static_cast<std::size_t>(packet->size));
            frame.bgr.release();
            const AVCodecParameters* par = format_->streams[stream_]->codecpar;
            frame.width = par->width;
            frame.height = par->height;
            return packet->size > 0;
        }
        if (avcodec_send_packet(decoder_, packet) < 0 || avcodec_receive_frame(decoder_, decoded_) < 0) {
            return false;
        }
        const int w = decoded_->width;
        const int h = decoded_->height;
        sws_ = sws_getCachedContext(sws_, w, h, static_cast<AVPixelFormat>(decoded_->format), w, h,
                                    AV_PIX_FMT_BGR24, SWS_BILINEAR, nullptr, nullptr, nullptr);
        if (sws_ == nullptr) {
            return false;
        }
        frame.bgr.create(h, w, CV_8UC3);
        std::uint8_t* dst[4] = {frame.bgr.data, nullptr, nullptr, nullptr};
        int dstStride[4] = {static_cast<int>(frame.bgr.step), 0, 0, 0};
        sws_scale(sws_, decoded_->data, decoded_->linesize, 0, h, dst, dstStride);
        frame.jpeg.clear();
        frame.width = w;
        frame.height = h;
        return true;
    }

    // Files play at their own frame rate (by timestamps).
    void pace(double ptsS)
    {
        if (ptsS < 0.0) {
            return;
        }
        const std::int64_t now = steadyNowUs();
        if (paceStartUs_ == 0) {
            paceStartUs_ = now;
            paceStartPts_ = ptsS;
            return;
        }
        const std::int64_t due = paceStartUs_ + static_cast<std::int64_t>((ptsS - paceStartPts_) * 1e6);
        waker_.sleepUntil(due);
    }

    CameraConfig config_;
    CameraSettings settings_;
    bool isHttp_ = false;
    bool isV4l2_ = false;
    bool isFile_ = false;
    std::atomic<bool> interrupted_{false};  // polled by FFmpeg's interrupt callback
    Waker waker_;                           // cuts the pacing sleep short
    std::atomic<std::int64_t> deadlineUs_{0};
    AVFormatContext* format_ = nullptr;
    AVPacket* packet_ = nullptr;  // reused for every read
    AVCodecContext* decoder_ = nullptr;
    AVFrame* decoded_ = nullptr;
    SwsContext* sws_ = nullptr;
    int stream_ = -1;
    bool passthrough_ = false;
    std::int64_t paceStartUs_ = 0;
    double paceStartPts_ = 0.0;
};

}  // namespace

Expected<std::unique_ptr<FrameSource>> createFrameSource(const CameraConfig& config,
                                                         const MotionFeed* motion)
{
    const std::string& src = config.source;
    if (src.rfind("sim://", 0) == 0) {
        return createSimSource(config, motion);
    }
    std::error_code ec;
    if (std::filesystem::is_directory(src, ec)) {
        return createClipSource(config);
    }
    const bool isUrl = src.find("://") != std::string::npos;
    // A missing /dev/videoN is not fatal: a USB camera may be plugged in
    // later; the capture thread reports it and retries with backoff.
    if (!isUrl && !isV4l2Source(src) && !std::filesystem::exists(src, ec)) {
        return Status::error("camera.source '" + src + "' is neither a URL, sim://NAME, nor an existing "
                             "file, clip folder or device");
    }
    if (isUrl && src.rfind("http://", 0) != 0 && src.rfind("https://", 0) != 0 &&
        src.rfind("file://", 0) != 0) {
        return Status::error("camera.source '" + redactCredentials(src) +
                             "': unsupported scheme (http, https, file, sim)");
    }
    static std::once_flag networkInit;
    std::call_once(networkInit, [] {
        avformat_network_init();
        av_log_set_level(AV_LOG_ERROR);
    });
    return std::unique_ptr<FrameSource>(std::make_unique<FfmpegSource>(config));
}

// ------------------------------------------------------------ capture thread --

CaptureThread::CaptureThread(CameraConfig config, std::unique_ptr<FrameSource> source,
                             LatestSlot<CapturedFrame>& slot)
    : config_(std::move(config)), source_(std::move(source)), slot_(slot),
      description_(source_->describe())
{
}

CaptureThread::~CaptureThread() { stop(); }

void CaptureThread::start() { thread_ = std::thread([this] { run(); }); }

void CaptureThread::stop()
{
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    source_->interrupt();
    if (thread_.joinable()) {
        thread_.join();
    }
}

Status CaptureThread::applySettings(const CameraSettings& settings)
{
    {
        std::lock_guard lock(mutex_);
        pendingSettings_ = settings;
    }
    wake_.notify_all();
    source_->interrupt();  // a blocked read returns; the loop reopens with the new settings
    return Status::ok();
}

std::string CaptureThread::lastError() const
{
    std::lock_guard lock(mutex_);
    return lastError_;
}

bool CaptureThread::settingsPending() const
{
    std::lock_guard lock(mutex_);
    return pendingSettings_.has_value();
}

void CaptureThread::setError(const std::string& error)
{
    std::lock_guard lock(mutex_);
    lastError_ = error;
}

double CaptureThread::measuredFps() const
{
    std::lock_guard lock(mutex_);
    const std::int64_t now = steadyNowUs();
    const auto recent = std::count_if(fpsWindow_.begin(), fpsWindow_.end(),
                                      [now](std::int64_t t) { return now - t <= 2'000'000; });
    return static_cast<double>(recent) / 2.0;
}

void CaptureThread::sleepInterruptible(int ms)
{
    // Wakes for stop() and for new settings (a camera that failed with the
    // old ones is retried at once).
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop_.load() || pendingSettings_.has_value(); });
}

void CaptureThread::run()
{
    int backoffMs = config_.reconnectMinMs;
    while (!stop_) {
        {
            std::lock_guard lock(mutex_);
            if (pendingSettings_) {
                if (Status s = source_->applySettings(*pendingSettings_); !s) {
                    lastError_ = s.message();
                }
                pendingSettings_.reset();
            }
        }
        stats_.openAttempts++;
        if (Status s = source_->open(); !s) {
            stats_.connected = false;
            setError(s.message());
            spdlog::warn("capture: {} (retry in {} ms)", s.message(), backoffMs);
            sleepInterruptible(backoffMs);
            backoffMs = std::min(backoffMs * 2, config_.reconnectMaxMs);
            continue;
        }
        spdlog::info("capture: streaming from {}", source_->describe());
        stats_.connected = true;
        bool ended = false;
        while (!stop_) {
            CapturedFrame frame;
            auto got = source_->read(frame);
            if (!got || !*got) {
                if (!got && !settingsPending()) {  // a settings change interrupts the read on purpose
                    setError(got.error());
                    spdlog::warn("capture: {}", got.error());
                }
                ended = got.hasValue();
                break;
            }
            frame.captureUs = systemNowUs();
            frame.arrivalSteadyUs = steadyNowUs();
            frame.index = nextIndex_++;
            backoffMs = config_.reconnectMinMs;
            stats_.framesReceived++;
            stats_.width = frame.width;
            stats_.height = frame.height;
            stats_.lastFrameSteadyUs = frame.arrivalSteadyUs;
            {
                std::lock_guard lock(mutex_);
                fpsWindow_.push_back(frame.arrivalSteadyUs);
                if (fpsWindow_.size() > 256) {
                    fpsWindow_.erase(fpsWindow_.begin(), fpsWindow_.begin() + 128);
                }
                if (pendingSettings_) {
                    break;
                }
            }
            if (config_.asFastAsPossible) {
                // Offline processing: do not drop frames, wait for the pipeline.
                slot_.waitEmpty(std::chrono::seconds(5));
            }
            slot_.put(std::move(frame));
        }
        source_->close();
        stats_.connected = false;
        if (!stop_ && stats_.framesReceived > 0) {
            stats_.reconnects++;
        }
        if (ended) {
            spdlog::info("capture: end of {}", source_->describe());
            break;
        }
        if (!stop_) {
            sleepInterruptible(backoffMs);
            backoffMs = std::min(backoffMs * 2, config_.reconnectMaxMs);
        }
    }
    finished_ = true;
}

}  // namespace activelight::agent
