// PlotWidget: strip chart drawn with QPainter.
#include "activelight/console/plot_widget.h"

#include <QPainter>
#include <QPainterPath>

#include <algorithm>
#include <cmath>

namespace activelight::console {

PlotWidget::PlotWidget(QString title, QString unit, QColor color, QWidget* parent)
    : QWidget(parent), title_(std::move(title)), unit_(std::move(unit)), color_(std::move(color))
{
    clock_.start();
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
}

void PlotWidget::addSample(double value)
{
    if (!std::isfinite(value)) {
        return;
    }
    const qint64 now = clock_.elapsed();
    samples_.push_back({now, value});
    trim(now);
    update();
}

void PlotWidget::clear()
{
    samples_.clear();
    update();
}

void PlotWidget::trim(qint64 now)
{
    while (!samples_.empty() && (now - samples_.front().ms > windowMs_ || samples_.size() > kMaxSamples)) {
        samples_.pop_front();
    }
}

void PlotWidget::paintEvent(QPaintEvent*)
{
    QPainter p(this);
    p.setRenderHint(QPainter::Antialiasing);
    p.fillRect(rect(), QColor(24, 26, 32));
    const QRectF plot = QRectF(rect()).adjusted(40, 18, -6, -14);
    p.setPen(QColor(60, 64, 74));
    p.drawRect(plot);

    const qint64 now = clock_.elapsed();
    double hi = samples_.empty() ? floor_ + 1.0 : floor_ + 1e-6;
    for (const auto& s : samples_) {
        hi = std::max(hi, s.value);
    }
    // Round the top up to a 1-2-5 step so the axis does not jitter every sample.
    const double span = hi - floor_;
    const double mag = std::pow(10.0, std::floor(std::log10(span)));
    const double top = floor_ + mag * (span <= mag ? 1 : span <= 2 * mag ? 2 : span <= 5 * mag ? 5 : 10);

    QFont small = font();
    small.setPointSizeF(small.pointSizeF() * 0.85);
    p.setFont(small);
    p.setPen(QColor(150, 155, 165));
    p.drawText(QRectF(0, plot.top() - 6, 37, 14), Qt::AlignRight, QString::number(top, 'g', 3));
    p.drawText(QRectF(0, plot.bottom() - 8, 37, 14), Qt::AlignRight, QString::number(floor_, 'g', 3));
    p.drawText(QRectF(plot.left(), plot.bottom() + 1, plot.width(), 13), Qt::AlignLeft,
               tr("-%1 min").arg(windowMs_ / 60000));
    p.drawText(QRectF(plot.left(), plot.bottom() + 1, plot.width(), 13), Qt::AlignRight, tr("now"));

    QString heading = title_;
    if (!samples_.empty()) {
        heading += QStringLiteral(":  %1 %2").arg(samples_.back().value, 0, 'f', samples_.back().value < 10 ? 2 : 1).arg(unit_);
    }
    p.setPen(Qt::white);
    p.setFont(font());
    p.drawText(QRectF(plot.left(), 0, plot.width(), 17), Qt::AlignLeft | Qt::AlignVCenter, heading);

    if (samples_.size() < 2) {
        return;
    }
    QPainterPath path;
    bool first = true;
    for (const auto& s : samples_) {
        const double x = plot.right() - double(now - s.ms) / double(windowMs_) * plot.width();
        const double y = plot.bottom() - (std::clamp(s.value, floor_, top) - floor_) / (top - floor_) * plot.height();
        if (first) {
            path.moveTo(x, y);
            first = false;
        } else {
            path.lineTo(x, y);
        }
    }
    p.setClipRect(plot);
    p.setPen(QPen(color_, 1.5));
    p.drawPath(path);
}

}  // namespace activelight::console
