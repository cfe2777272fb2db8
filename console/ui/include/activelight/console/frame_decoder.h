// Decodes the JPEGs of frame bundles on a worker thread through latest-value
// slots: a newer bundle replaces one not yet decoded, a newer image replaces
// one the GUI has not yet taken. Frames are dropped, never queued.
#pragma once

#include <QImage>
#include <QMutex>
#include <QObject>
#include <QThread>

#include <cstdint>
#include <memory>
#include <optional>

namespace activelight::proto {
class FrameBundle;
}

namespace activelight::console {

struct DecodedFrame {
    std::shared_ptr<const proto::FrameBundle> bundle;
    QImage live;          // empty when the bundle had no or an undecodable live JPEG
    QImage subtracted;    // likewise for the background-subtracted JPEG
    std::int64_t receivedUs = 0;  // console clock when the bundle arrived
};

class DecodeWorker;

class LatestFrameDecoder final : public QObject {
    Q_OBJECT
public:
    explicit LatestFrameDecoder(QObject* parent = nullptr);
    ~LatestFrameDecoder() override;

    // Thread-safe; called on the GUI thread as bundles arrive.
    void submit(std::shared_ptr<const proto::FrameBundle> bundle, std::int64_t receivedUs);
    // The newest decoded frame, if one is waiting (GUI thread, after frameReady).
    std::optional<DecodedFrame> take();
    // Bundles or images replaced before use (the console's own frame drops).
    std::uint64_t dropped() const;
    std::uint64_t decodeErrors() const;
    void resetCounters();

signals:
    // At most one outstanding notification; call take() in the slot.
    void frameReady();

private:
    friend class DecodeWorker;
    void decodePending();  // worker thread

    QThread thread_;
    DecodeWorker* worker_ = nullptr;  // lives on thread_
    mutable QMutex mutex_;  // guards every member below
    std::shared_ptr<const proto::FrameBundle> pending_;
    std::int64_t pendingReceivedUs_ = 0;
    bool decodeScheduled_ = false;
    std::optional<DecodedFrame> ready_;
    bool notifyScheduled_ = false;
    std::uint64_t dropped_ = 0;
    std::uint64_t decodeErrors_ = 0;
};

}  // namespace activelight::console
