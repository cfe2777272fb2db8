// Small QPainter strip chart of one value over the last minutes.
#pragma once

#include <QColor>
#include <QElapsedTimer>
#include <QString>
#include <QWidget>

#include <deque>

namespace activelight::console {

class PlotWidget final : public QWidget {
    Q_OBJECT
public:
    PlotWidget(QString title, QString unit, QColor color, QWidget* parent = nullptr);

    // Adds a sample at the current time; samples older than the window go.
    void addSample(double value);
    void clear();
    void setWindowSeconds(int seconds) { windowMs_ = qint64(seconds) * 1000; }
    // A fixed lower bound of the y axis (e.g. 0); the upper bound follows the data.
    void setFloor(double floor) { floor_ = floor; }
    int sampleCount() const { return static_cast<int>(samples_.size()); }
    double lastValue() const { return samples_.empty() ? 0.0 : samples_.back().value; }
    QSize sizeHint() const override { return {260, 90}; }
    QSize minimumSizeHint() const override { return {160, 70}; }

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    struct Sample {
        qint64 ms;
        double value;
    };
    void trim(qint64 now);

    QString title_;
    QString unit_;
    QColor color_;
    QElapsedTimer clock_;
    std::deque<Sample> samples_;
    qint64 windowMs_ = 180'000;
    double floor_ = 0.0;
    static constexpr std::size_t kMaxSamples = 6000;  // bounds memory at 30 samples/s over 3 min
};

}  // namespace activelight::console
