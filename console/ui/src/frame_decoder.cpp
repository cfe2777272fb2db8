// LatestFrameDecoder: off-GUI-thread JPEG decoding with latest-value slots.
#include "activelight/console/frame_decoder.h"

#include "activelight.pb.h"

#include <QBuffer>
#include <QImageReader>
#include <QMetaObject>
#include <QMutexLocker>

namespace activelight::console {

// Runs decodePending() on the worker thread when invoked through the queue.
class DecodeWorker final : public QObject {
    Q_OBJECT
public:
    explicit DecodeWorker(LatestFrameDecoder* owner) : owner_(owner) {}
public slots:
    void run() { owner_->decodePending(); }
private:
    LatestFrameDecoder* owner_;
};

namespace {

// Larger than any camera the agent supports (Axis 212: 1024x768) by far, yet
// bounds what a hostile JPEG header can make us allocate.
constexpr qint64 kMaxPixels = 4096LL * 4096LL;

QImage decodeJpeg(const std::string& bytes, bool& failed)
{
    if (bytes.empty()) {
        return {};
    }
    QByteArray data = QByteArray::fromRawData(bytes.data(), static_cast<qsizetype>(bytes.size()));
    QBuffer buffer(&data);
    buffer.open(QIODevice::ReadOnly);
    QImageReader reader(&buffer, "jpg");
    const QSize size = reader.size();
    QImage image;
    if (!size.isValid() || qint64(size.width()) * size.height() > kMaxPixels || !reader.read(&image)) {
        failed = true;
        return {};
    }
    // Painting RGB32 is the fastest path for QPainter on every platform.
    return image.convertToFormat(QImage::Format_RGB32);
}

}  // namespace

LatestFrameDecoder::LatestFrameDecoder(QObject* parent) : QObject(parent)
{
    thread_.setObjectName(QStringLiteral("jpeg-decode"));
    worker_ = new DecodeWorker(this);
    worker_->moveToThread(&thread_);
    connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
    thread_.start();
}

LatestFrameDecoder::~LatestFrameDecoder()
{
    thread_.quit();
    thread_.wait();
    // The worker has stopped; release what it left under the lock it wrote it
    // under, so the hand-over is visible to ThreadSanitizer (QThread::wait is
    // not, in an uninstrumented Qt).
    QMutexLocker lock(&mutex_);
    pending_.reset();
    ready_.reset();
}

void LatestFrameDecoder::submit(std::shared_ptr<const proto::FrameBundle> bundle, std::int64_t receivedUs)
{
    QMutexLocker lock(&mutex_);
    if (pending_) {
        ++dropped_;
    }
    pending_ = std::move(bundle);
    pendingReceivedUs_ = receivedUs;
    if (!decodeScheduled_) {
        decodeScheduled_ = true;
        QMetaObject::invokeMethod(worker_, &DecodeWorker::run, Qt::QueuedConnection);
    }
}

void LatestFrameDecoder::decodePending()
{
    DecodedFrame frame;
    {
        QMutexLocker lock(&mutex_);
        decodeScheduled_ = false;
        if (!pending_) {
            return;
        }
        frame.bundle = std::move(pending_);
        frame.receivedUs = pendingReceivedUs_;
        pending_.reset();
    }
    bool failed = false;
    frame.live = decodeJpeg(frame.bundle->live_jpeg(), failed);
    frame.subtracted = decodeJpeg(frame.bundle->subtracted_jpeg(), failed);
    bool notify = false;
    {
        QMutexLocker lock(&mutex_);
        if (failed) {
            ++decodeErrors_;
        }
        if (ready_) {
            ++dropped_;
        }
        ready_ = std::move(frame);
        notify = !notifyScheduled_;
        notifyScheduled_ = true;
    }
    if (notify) {
        QMetaObject::invokeMethod(this, &LatestFrameDecoder::frameReady, Qt::QueuedConnection);
    }
}

std::optional<DecodedFrame> LatestFrameDecoder::take()
{
    QMutexLocker lock(&mutex_);
    notifyScheduled_ = false;
    std::optional<DecodedFrame> out = std::move(ready_);
    ready_.reset();
    return out;
}

std::uint64_t LatestFrameDecoder::dropped() const
{
    QMutexLocker lock(&mutex_);
    return dropped_;
}

std::uint64_t LatestFrameDecoder::decodeErrors() const
{
    QMutexLocker lock(&mutex_);
    return decodeErrors_;
}

void LatestFrameDecoder::resetCounters()
{
    QMutexLocker lock(&mutex_);
    dropped_ = 0;
    decodeErrors_ = 0;
}

}  // namespace activelight::console

#include "frame_decoder.moc"
