// Building blocks of the lattice detector as stateless free functions: laser
// spot scoring and sub-pixel centroids, reference-lattice indexing, robust
// rig-motion estimation. The detector (createDetector("lattice")) composes them.
#pragma once

#include "activelight/base/status.h"

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace activelight::vision {

// Linear colour score of a pixel: weights . (B, G, R) + offset. Learned from
// calibration frames (Fisher discriminant of spot against background pixels),
// so it follows the camera's colour level, the surface and the renderer; the
// weights are constrained and clipped red handled so a saturated white core
// scores at least as high as the red halo around it.
struct SpotScorer {
    cv::Vec3f weights{0.0F, 0.0F, 1.0F};  // B, G, R
    float offset = 0.0F;

    float score(const std::uint8_t* bgr) const
    {
        const float linear = weights[0] * bgr[0] + weights[1] * bgr[1] + weights[2] * bgr[2] + offset;
        if (bgr[2] < kSaturated) {
            return linear;
        }
        // Red is clipped: green and blue rising further mean a brighter spot
        // (white core), never a less laser-like pixel, so they may only add.
        const float core = weights[2] * 255.0F + std::max(weights[1], 0.0F) * bgr[1] +
                           std::max(weights[0], 0.0F) * bgr[0] + offset;
        return std::max(linear, core);
    }

    static constexpr std::uint8_t kSaturated = 250;
};

// The score of every pixel of `bgr` (CV_32F, same size).
cv::Mat scoreImage(const cv::Mat& bgr, const SpotScorer& scorer);

// SpotScorer::score of `count` consecutive BGR pixels into `out`, 16 pixels
// at a time where SIMD is available; bit-identical to the scalar score.
void scoreRow(const SpotScorer& scorer, const std::uint8_t* bgr, int count, float* out);

// Red channel with a mild penalty on the other two: the scorer used before
// anything is learned.
SpotScorer defaultSpotScorer();

// Fisher discriminant of the pixels at `spots` (3x3 around each) against the
// pixels between them, normalised so the mean background scores 0 and the
// mean spot centre scores 1. Falls back to defaultSpotScorer() (scaled) when
// there are too few samples.
SpotScorer learnSpotScorer(const cv::Mat& frameBgr, std::span<const cv::Point2f> spots);

// Sub-pixel centre of the spot near `guess`, after subtracting the local
// background (the lower half of the window border). Moments: score-weighted
// centroid in a (2*halfSize+1)^2 window, re-centred until it settles; right
// for isolated and saturated (flat-topped) spots. GaussianPeak: a three-point
// Gaussian fit in x and y around `guess`, which must be the spot's brightest
// pixel; right for spots packed closer than a window, whose neighbours would
// pull a centroid.
// Returns nothing when there is no spot (peak not above `minContrast` in
// score units) or the window leaves the image.
enum class CentroidMethod { Moments, GaussianPeak };
struct Centroid {
    cv::Point2f center;
    float peak = 0.0F;  // background-subtracted peak score
};
std::optional<Centroid> refineCentroid(const cv::Mat& frameBgr, const SpotScorer& scorer,
                                       cv::Point2f guess, int halfSize, float minContrast,
                                       CentroidMethod method = CentroidMethod::Moments);

// Candidate laser spots over the whole frame (calibration only, not per
// frame): local maxima of the top-hat of the score, above a threshold set
// from the frame's own robust noise level, refined to sub-pixel centres.
std::vector<Centroid> findSpots(const cv::Mat& frameBgr, const SpotScorer& scorer);

// Dot identities: row 0 nearest the rover (bottom of the image), column 0
// leftmost. Built by walking the nearest-neighbour lattice from a central
// seed along its two principal directions, so it tolerates rotation up to
// about 40 degrees, any shift, missing dots and stray detections.
struct LatticeIndex {
    int rows = 0;
    int cols = 0;
    std::vector<cv::Point2f> position;  // rows*cols, row-major
    std::vector<std::uint8_t> found;    // 1 where a spot was assigned
};
Expected<LatticeIndex> indexLattice(std::span<const cv::Point2f> spots, int maxRows, int maxCols);

// Row offsets of the links between neighbouring spots of a lattice: per
// dot (rows*cols, row-major), how many rows further than `base` has it the
// spot to its right (`across`) and the spot above it (`along`) lie; NaN
// where unknown.
struct LatticeLinks {
    std::vector<float> across;
    std::vector<float> along;
};

// Identities chosen over several frames of the same pattern. One frame's
// walk can take a wrong link (a stray spot where a dot is missing, a spot
// on a stone a fraction of a row up, a step bridged onto the neighbouring
// row) and index everything it reaches through it a row off: a block of
// columns, a staircase. Other frames miss other dots and lie on other
// ground, so their walks go wrong elsewhere if at all. Each link between
// neighbouring spots of `base` (along its rows and along its columns)
// takes the row offset most frames give the spots at its place (each frame
// aligned by the translation most spot pairs agree on; `base` itself votes
// for its own links): a frame's wrong link disagrees only there. The spots
// are then indexed again along the links most frames agree on (a spanning
// tree from the best agreed links), each relabelled by the offsets summed
// along it. Only relative identities can be told from the spots; the
// whole lattice's offset is left to the rig. At most `maxRows` rows (the
// window holding most spots). With `geometry` (the offsets the pattern's
// own geometry shows, e.g. against a rig), a link the frames vote off is
// changed only where the geometry shows that offset too (within about a
// third of a row), and not used at all where it does not. Returns the
// number of spots relabelled.
int voteLatticeIdentities(LatticeIndex& base, std::span<const LatticeIndex> others, int maxRows, int maxCols,
                          const LatticeLinks* geometry = nullptr);

// Robust 2D translation (Cauchy-weighted IRLS with scale `scalePx`, seeded
// by the component-wise median) of `measured` against `reference`; entries
// with weight 0 are ignored. Obstacle dots are outliers and do not drag it.
std::optional<cv::Point2f> robustTranslation(std::span<const cv::Point2f> reference,
                                             std::span<const cv::Point2f> measured,
                                             std::span<const float> weights, float scalePx);


// The rig's common motion as a translation plus a small linear deformation
// about `origin`: a reference point p moves to
// p + shift + linear * (p - origin). Pitch and bounce change the row spacing
// (far rows move more than near ones), roll tilts the rows; a translation
// alone leaves those as residuals that grow towards the pattern's edges.
struct RigMotion {
    cv::Point2f shift{0.0F, 0.0F};
    cv::Matx22f linear = cv::Matx22f::zeros();

    cv::Point2f displacement(cv::Point2f reference, cv::Point2f origin) const
    {
        return shift + linear * (reference - origin);
    }
};

// Robust fit of a RigMotion (Cauchy-weighted IRLS with scale `scalePx`,
// seeded by robustTranslation) of `measured` against `reference`; entries
// with weight 0 are ignored. `priorPx` is the prior standard deviation of
// the deformation's displacement at the weighted RMS distance from `origin`
// (0 gives a translation only): the linear part is shrunk towards zero, so
// a few dots (an obstacle) cannot pass themselves off as a deformation.
std::optional<RigMotion> robustRigMotion(std::span<const cv::Point2f> reference,
                                         std::span<const cv::Point2f> measured,
                                         std::span<const float> weights, cv::Point2f origin,
                                         float scalePx, float priorPx);

}  // namespace activelight::vision
