// Internal: MeanShift and CamShift over a sparse laser-probability image.
//
// The back-projection of the laser's hue is zero wherever the segmentation
// found no laser (most of the pattern's region), so the detector keeps only
// its non-zero pixels, row by row, and computes the windows' moments from
// them with integer sums. The window arithmetic is cv::meanShift's and
// cv::CamShift's (OpenCV 4: whole-pixel moves, the same stop rule, the
// CamShift window grown by 10 px for the final moments, the same box); the
// tests check that both give the same windows and boxes.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace activelight::vision::detail {

// Raw moments of a window, coordinates relative to its top-left corner,
// pixel values as they are (0..255): exact integers.
struct WindowMoments {
    std::int64_t m00 = 0;
    std::int64_t m10 = 0;
    std::int64_t m01 = 0;
    std::int64_t m20 = 0;
    std::int64_t m11 = 0;
    std::int64_t m02 = 0;
};

// The non-zero pixels of an 8-bit image, row by row, with running sums of
// v, v x, v x^2 and v x^3 along each row, and per row the first pixel at or
// after every 16th column: the sums over any run of a row cost two short
// walks from there, so a window's moments cost a few operations per row,
// whatever its size and however often MeanShift moves it.
class SparseProbability {
public:
    // Sums over some pixels of one row: v, v x, v x^2 exactly, v x^3 in
    // floating point; x is the column in the image.
    struct RowSums {
        std::int64_t s0 = 0;
        std::int64_t s1 = 0;
        std::int64_t s2 = 0;
        double s3 = 0.0;
    };

    // Starts an image of `size` (at most 65534 columns) with no pixels;
    // rows are then appended in order, top to bottom. Keeps its buffers.
    void reset(cv::Size size);
    // The next row's non-zero pixels: columns (increasing) and values.
    void appendRow(std::span<const std::uint16_t> columns, std::span<const std::uint8_t> values);

    // Writes the next row pixel by pixel: add() by increasing x, at most
    // `capacity` pixels (zero values are skipped), then finish() once. A
    // writer that goes by 16-column blocks may call startBlock(b) before the
    // pixels of each block b = 0, 1, ..., width / 16 in turn (all of them),
    // else finish() finds the blocks' first pixels itself.
    class RowWriter {
    public:
        RowWriter(SparseProbability& image, size_t capacity);
        void startBlock(int b)
        {
            blocks_[b] = static_cast<std::uint32_t>(at_ + n_);
            marked_ = true;
        }
        void add(int x, std::uint8_t value)
        {
            // Written in any case, kept only when non-zero: no branch.
            xs_[n_] = static_cast<std::uint16_t>(x);
            c0_[n_] = r0_;
            c1_[n_] = r1_;
            c2_[n_] = r2_;
            c3_[n_] = r3_;
            n_ += value != 0 ? 1 : 0;
            const std::int64_t v = value;
            const std::int64_t vx = v * x;
            const std::int64_t vxx = vx * x;
            r0_ += v;
            r1_ += vx;
            r2_ += vxx;
            r3_ += static_cast<double>(vxx) * static_cast<double>(x);
        }
        void finish();

    private:
        SparseProbability& image_;
        size_t capacity_;
        size_t at_;                 // the row's first slot
        std::uint32_t* blocks_;     // the row's block starts
        bool marked_ = false;
        std::uint16_t* xs_;
        std::int64_t* c0_;
        std::int64_t* c1_;
        std::int64_t* c2_;
        double* c3_;
        size_t n_ = 0;
        std::int64_t r0_ = 0;
        std::int64_t r1_ = 0;
        std::int64_t r2_ = 0;
        double r3_ = 0.0;
    };

    // The non-zero pixels of an 8UC1 image.
    void assign(const cv::Mat& prob);

    cv::Size size() const { return size_; }
    // Non-zero pixels.
    size_t count() const { return used_ - rows(); }

    // Sums over row y's pixels with from <= x < to (zero outside the image).
    RowSums rowSums(int y, int from, int to) const;
    // Sums over consecutive runs of row y: out[k] over cuts[k] <= x <
    // cuts[k + 1] (cuts increasing, out one shorter than cuts).
    void rowRuns(int y, std::span<const int> cuts, std::span<RowSums> out) const;

    // Moments of the window r (clipped to the image); second order too
    // when `second` is set (else m20, m11, m02 stay 0).
    WindowMoments moments(cv::Rect r, bool second) const;

private:
    size_t rows() const { return rowBegin_.size() - 1; }
    void reserve(size_t slots);
    // First slot of row y whose x is >= x (0 <= x <= width; the row's
    // sentinel when none is).
    size_t find(int y, int x) const
    {
        size_t i = blocks_[static_cast<size_t>(y) * blocksPerRow_ + static_cast<size_t>(x >> 4)];
        while (static_cast<int>(xs_[i]) < x) {
            ++i;
        }
        return i;
    }

    cv::Size size_;
    // Per row: its pixels' x, then a sentinel slot; c*_ hold, per slot, the
    // sums over the row's pixels before it (the sentinel: the row's total).
    std::vector<std::uint16_t> xs_;
    std::vector<std::int64_t> c0_;
    std::vector<std::int64_t> c1_;
    std::vector<std::int64_t> c2_;
    std::vector<double> c3_;
    size_t used_ = 0;  // slots in use (the vectors only grow)
    std::vector<std::uint32_t> rowBegin_;  // first slot of each row, and one past the last row
    // Per row, for each block b of 16 columns (b = 0 .. width / 16), the
    // first slot whose x is >= 16 b.
    std::vector<std::uint32_t> blocks_;
    size_t blocksPerRow_ = 1;
};

// The laser hue's back-projection of the pixels of `bgr` (8UC3) that `mask`
// (8UC1, same size, 0 or 255) marks: lut[hue] with OpenCV's 8-bit hue
// (0..179, cv::COLOR_BGR2HSV), only its non-zero values kept.
void maskedHueBackProjection(const cv::Mat& bgr, const cv::Mat& mask,
                             const std::array<std::uint8_t, 180>& lut, SparseProbability& out);

// cv::meanShift on the sparse image: moves `window` (clipped to the image)
// to the mass centre until it moves by less than criteria.epsilon (compared
// as OpenCV does: squared whole-pixel move < round(eps^2)) or maxCount
// iterations ran. Returns the number of iterations.
int meanShift(const SparseProbability& prob, cv::Rect& window, const cv::TermCriteria& criteria);

// cv::CamShift on the sparse image: meanShift, then the window grown by
// 10 px gives the box (centre, axes 4 sigma, angle) and the next window.
cv::RotatedRect camShift(const SparseProbability& prob, cv::Rect& window,
                         const cv::TermCriteria& criteria);

}  // namespace activelight::vision::detail
