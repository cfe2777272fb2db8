// VideoView: aspect-preserving image display with detection overlays.
#include "activelight/console/video_view.h"

#include "activelight.pb.h"

#include <QPainter>
#include <QPainterPath>
#include <QTransform>

#include <algorithm>
#include <cmath>

namespace activelight::console {
namespace {

const QColor kReferenceColor(0, 200, 255);
const QColor kDetectedColor(60, 255, 90);
const QColor kHazardColor(255, 40, 40);
const QColor kMissingColor(200, 200, 200);
const QColor kPoseColor(255, 220, 0);
const QColor kWarningColor(255, 30, 30);
constexpr std::uint64_t kMaxDots = 10000;  // far above the 20 x 20 lattice; bounds paint time
constexpr int kMaxRegions = 64;

}  // namespace

QString obstacleKindName(int kind)
{
    switch (kind) {
    case proto::OBSTACLE_KIND_POSITIVE: return QStringLiteral("POSITIVE obstacle (raised: rock, wall)");
    case proto::OBSTACLE_KIND_NEGATIVE: return QStringLiteral("NEGATIVE obstacle (trench, precipice)");
    default: return QStringLiteral("Obstacle");
    }
}

VideoView::VideoView(QString title, QWidget* parent)
    : QWidget(parent), title_(std::move(title)), placeholder_(QStringLiteral("No video"))
{
    setMinimumSize(240, 180);
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
    setAttribute(Qt::WA_OpaquePaintEvent);
}

void VideoView::setFrame(QImage image, std::shared_ptr<const proto::Detection> detection, QSize sourceSize)
{
    image_ = std::move(image);
    detection_ = std::move(detection);
    sourceSize_ = sourceSize.isValid() && !sourceSize.isEmpty() ? sourceSize : image_.size();
    update();
}

void VideoView::clearFrame(const QString& placeholder)
{
    image_ = QImage();
    detection_.reset();
    placeholder_ = placeholder;
    stats_ = {};
    update();
}

void VideoView::setOverlayOptions(const OverlayOptions& options)
{
    options_ = options;
    update();
}

void VideoView::setWarning(bool active, bool flashPhase)
{
    if (warning_ == active && flashPhase_ == flashPhase) {
        return;
    }
    warning_ = active;
    flashPhase_ = flashPhase;
    update();
}

QRect VideoView::imageRect() const
{
    if (image_.isNull()) {
        return {};
    }
    const QRect area = rect().adjusted(6, 6, -6, -6);
    QSize scaled = image_.size().scaled(area.size(), Qt::KeepAspectRatio);
    QRect target(QPoint(0, 0), scaled);
    target.moveCenter(area.center());
    return target;
}

void VideoView::paintEvent(QPaintEvent*)
{
    QPainter painter(this);
    painter.fillRect(rect(), QColor(18, 18, 22));
    stats_ = {};
    if (image_.isNull()) {
        painter.setPen(QColor(150, 150, 160));
        painter.drawText(rect(), Qt::AlignCenter, placeholder_);
    } else {
        const QRect target = imageRect();
        painter.setRenderHint(QPainter::SmoothPixmapTransform);
        painter.drawImage(target, image_);
        painter.setRenderHint(QPainter::Antialiasing);
        paintOverlays(painter, target);
    }
    // Title chip top-left.
    painter.setRenderHint(QPainter::Antialiasing);
    QFont font = painter.font();
    font.setBold(true);
    painter.setFont(font);
    const QRect chip = painter.fontMetrics().boundingRect(title_).adjusted(-6, -3, 6, 3).translated(14, 14 + painter.fontMetrics().ascent());
    painter.fillRect(chip, QColor(0, 0, 0, 160));
    painter.setPen(Qt::white);
    painter.drawText(chip, Qt::AlignCenter, title_);
    if (warning_ && flashPhase_) {
        painter.setPen(QPen(kWarningColor, 10));
        painter.setBrush(Qt::NoBrush);
        painter.drawRect(rect().adjusted(5, 5, -5, -5));
    } else if (warning_) {
        painter.setPen(QPen(kWarningColor.darker(180), 10));
        painter.drawRect(rect().adjusted(5, 5, -5, -5));
    }
}

void VideoView::paintOverlays(QPainter& painter, const QRect& target)
{
    if (!detection_ || sourceSize_.isEmpty()) {
        return;
    }
    QTransform toWidget;
    toWidget.translate(target.left(), target.top());
    toWidget.scale(double(target.width()) / sourceSize_.width(), double(target.height()) / sourceSize_.height());
    painter.save();
    painter.setClipRect(target);
    paintDots(painter, toWidget);
    paintPoseAndRegions(painter, toWidget);
    painter.restore();
}

void VideoView::paintDots(QPainter& painter, const QTransform& toWidget)
{
    const proto::DotGrid& dots = detection_->dots();
    // rows * cols comes from the network: compute it wide and never trust it past the arrays.
    const std::uint64_t declared = std::uint64_t(dots.rows()) * std::uint64_t(dots.cols());
    const int n = static_cast<int>(std::min<std::uint64_t>(declared, kMaxDots));
    // Small marks: a 20 x 20 lattice must stay readable over the image.
    const double radius = std::clamp(toWidget.m11() * 1.5, 1.5, 4.0);
    if (options_.referenceDots && dots.ref_x_size() >= n && dots.ref_y_size() >= n) {
        QColor ring = kReferenceColor;
        ring.setAlpha(170);
        painter.setPen(QPen(ring, 1.0));
        painter.setBrush(Qt::NoBrush);
        for (int i = 0; i < n; ++i) {
            painter.drawEllipse(toWidget.map(QPointF(dots.ref_x(i), dots.ref_y(i))), radius + 1.0, radius + 1.0);
            ++stats_.referenceDots;
        }
    }
    if (!options_.detectedDots || dots.x_size() < n || dots.y_size() < n) {
        return;
    }
    for (int i = 0; i < n; ++i) {
        const auto state = i < dots.state_size() ? dots.state(i) : proto::DOT_STATE_FOUND;
        const bool hazard = i < dots.hazard_size() && dots.hazard(i);
        const QPointF p = toWidget.map(QPointF(dots.x(i), dots.y(i)));
        if (state == proto::DOT_STATE_MISSING) {
            painter.setPen(QPen(hazard ? kHazardColor : kMissingColor, 1.5));
            painter.drawLine(p + QPointF(-radius, -radius), p + QPointF(radius, radius));
            painter.drawLine(p + QPointF(-radius, radius), p + QPointF(radius, -radius));
        } else if (state == proto::DOT_STATE_WEAK) {
            // Matched, but its height is no measurement: a ring, not a dot.
            painter.setPen(QPen(hazard ? kHazardColor : kDetectedColor, 1.0));
            painter.setBrush(Qt::NoBrush);
            painter.drawEllipse(p, radius, radius);
        } else {
            const QColor c = hazard ? kHazardColor : kDetectedColor;
            painter.setPen(Qt::NoPen);
            painter.setBrush(state == proto::DOT_STATE_INTERPOLATED ? c.darker(160) : c);
            painter.drawEllipse(p, radius, radius);
        }
        ++stats_.detectedDots;
        stats_.hazardDots += hazard ? 1 : 0;
    }
}

void VideoView::paintPoseAndRegions(QPainter& painter, const QTransform& toWidget)
{
    const proto::PatternPose& pose = detection_->pose();
    if (options_.pose && pose.width() > 0 && pose.height() > 0) {
        QTransform poseT;
        poseT.translate(pose.center().x(), pose.center().y());
        poseT.rotate(pose.angle_deg());
        const QRectF box(-pose.width() / 2, -pose.height() / 2, pose.width(), pose.height());
        painter.setPen(QPen(kPoseColor, 2, Qt::DashLine));
        painter.setBrush(Qt::NoBrush);
        painter.drawPolygon((poseT * toWidget).map(QPolygonF(box)));
        const QPointF c = toWidget.map(QPointF(pose.center().x(), pose.center().y()));
        const QPointF s = toWidget.map(QPointF(pose.center().x() + pose.shift().x(), pose.center().y() + pose.shift().y()));
        painter.setPen(QPen(kPoseColor, 2));
        painter.drawLine(c, s);
        painter.drawEllipse(c, 3, 3);
        stats_.pose = true;
    }
    if (!detection_->obstacle()) {
        return;
    }
    QRectF labelAnchor;
    if (options_.regions) {
        for (const auto& r : detection_->regions()) {
            if (stats_.regions >= kMaxRegions) {
                break;
            }
            const QRectF wr = toWidget.mapRect(QRectF(r.x(), r.y(), r.width(), r.height()));
            painter.setPen(QPen(kHazardColor, 3));
            painter.setBrush(QColor(255, 0, 0, 60));
            painter.drawRect(wr);
            labelAnchor = labelAnchor.isNull() ? wr : labelAnchor;
            ++stats_.regions;
        }
    }
    if (!options_.labels) {
        return;
    }
    QString text = detection_->kind() == proto::OBSTACLE_KIND_NEGATIVE ? QStringLiteral("NEGATIVE")
                                                                        : QStringLiteral("POSITIVE");
    if (detection_->has_distance()) {
        text += QStringLiteral("  %1 m").arg(detection_->distance_m(), 0, 'f', 2);
    }
    if (!detection_->side().empty()) {
        text += QStringLiteral("  %1").arg(QString::fromStdString(detection_->side()));
    }
    QFont font = painter.font();
    font.setBold(true);
    font.setPointSizeF(font.pointSizeF() * 1.1);
    painter.setFont(font);
    QRectF box = painter.fontMetrics().boundingRect(text).adjusted(-5, -3, 5, 3);
    const QPointF at = labelAnchor.isNull() ? QPointF(12, painter.window().height() - 40.0)
                                            : labelAnchor.topLeft() - QPointF(0, box.height() + 4);
    box.moveTopLeft(at);
    // Keep the label inside the image even for regions at its edge.
    const QRectF bounds = toWidget.mapRect(QRectF(QPointF(0, 0), QSizeF(sourceSize_)));
    box.moveLeft(std::clamp(box.left(), bounds.left(), std::max(bounds.left(), bounds.right() - box.width())));
    box.moveTop(std::clamp(box.top(), bounds.top(), std::max(bounds.top(), bounds.bottom() - box.height())));
    painter.fillRect(box, QColor(160, 0, 0, 220));
    painter.setPen(Qt::white);
    painter.drawText(box, Qt::AlignCenter, text);
    stats_.label = true;
}

}  // namespace activelight::console
