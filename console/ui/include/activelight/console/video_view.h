// Widget showing one camera image scaled to fit (aspect ratio kept) with the
// detection's overlays drawn in image coordinates.
#pragma once

#include <QImage>
#include <QString>
#include <QWidget>

#include <memory>

class QPainter;

namespace activelight::proto {
class Detection;
}

namespace activelight::console {

// Which overlays are drawn; each one is switchable from the UI.
struct OverlayOptions {
    bool referenceDots = true;   // flat-ground reference positions
    bool detectedDots = true;    // measured positions (hazard dots in red)
    bool pose = true;            // pattern pose rectangle and vibration shift
    bool regions = true;         // obstacle regions
    bool labels = true;          // kind, side and distance next to the region
};

// What the last paint drew (lets tests and the status line check overlays).
struct OverlayStats {
    int referenceDots = 0;
    int detectedDots = 0;
    int hazardDots = 0;
    int regions = 0;
    bool pose = false;
    bool label = false;
};

class VideoView final : public QWidget {
    Q_OBJECT
public:
    explicit VideoView(QString title, QWidget* parent = nullptr);

    // sourceSize: the live frame's size, in which detection coordinates are
    // given (the image itself may be smaller, e.g. a reduced subtracted view).
    void setFrame(QImage image, std::shared_ptr<const proto::Detection> detection, QSize sourceSize);
    void clearFrame(const QString& placeholder);
    void setOverlayOptions(const OverlayOptions& options);
    // Draws the obstacle warning border when on (flashPhase alternates it).
    void setWarning(bool active, bool flashPhase);

    bool hasImage() const { return !image_.isNull(); }
    QSize imageSize() const { return image_.size(); }
    QRect imageRect() const;  // where the image is drawn, widget coordinates
    const OverlayStats& lastOverlayStats() const { return stats_; }
    QSize sizeHint() const override { return {480, 360}; }
    bool hasHeightForWidth() const override { return true; }
    int heightForWidth(int width) const override { return width * 3 / 4; }

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    void paintOverlays(QPainter& painter, const QRect& target);
    void paintDots(QPainter& painter, const QTransform& toWidget);
    void paintPoseAndRegions(QPainter& painter, const QTransform& toWidget);

    QString title_;
    QString placeholder_;
    QImage image_;
    QSize sourceSize_;
    std::shared_ptr<const proto::Detection> detection_;
    OverlayOptions options_;
    OverlayStats stats_;
    bool warning_ = false;
    bool flashPhase_ = false;
};

QString obstacleKindName(int kind);

}  // namespace activelight::console
