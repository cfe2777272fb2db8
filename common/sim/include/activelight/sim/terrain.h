// Procedural ground: per-surface heightfield (roughness), colour texture and
// laser reflectance, plus the ground-changing obstacles (trench, downstairs,
// precipice) as level cells. World frame: x forward at the start, y left, z up.
#pragma once

#include "activelight/sim/scenario.h"

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace activelight::sim {

struct SurfaceModel {
    cv::Vec3f baseBgr;        // linear albedo
    double laserReflectance;  // at 630 nm relative to a white diffuser
    double roughnessM;        // typical height deviation, metres (drives vibration too)
};
SurfaceModel surfaceModel(Surface s);

// An axis-aligned region whose ground is offset to `level` metres (negative
// obstacles). The precipice uses a level far below the laser's range.
struct GroundCell {
    double x0, x1, y0, y1;
    double level;
};

// Ground albedo and height sampled on a window of the world, regenerated when
// the region a frame needs leaves it. Values are a continuous function of world
// position (hashed lattice noise), so a new window matches the previous one.
class Terrain {
public:
    // texelM: texture sample spacing (metres). Heights use 1 cm samples.
    Terrain(Surface surface, std::uint32_t seed, double distractorsPer10m2, double texelM);

    void setCells(std::vector<GroundCell> cells) { cells_ = std::move(cells); }
    const std::vector<GroundCell>& cells() const { return cells_; }
    const SurfaceModel& model() const { return model_; }

    // Makes the window cover [x0,x1]x[y0,y1] (world metres), regenerating if
    // needed with extra room along the unit heading the rover drives.
    void ensure(double x0, double x1, double y0, double y1, double headingX = 1.0, double headingY = 0.0);

    // Ground height at (x, y): roughness + cell level. Outside the window the
    // roughness is 0.
    double height(double x, double y) const;
    // Cell level at (x, y) (0 outside every cell).
    double level(double x, double y) const;
    // Linear albedo (BGR) of the ground texture at (x, y).
    cv::Vec3f albedo(double x, double y) const;

    // Texture window (CV_8UC3, linear albedo * kAlbedoScale), rows along +y.
    const cv::Mat& texture() const { return texture_; }
    double windowX0() const { return x0_; }
    double windowY0() const { return y0_; }
    double texelM() const { return texel_; }
    static constexpr float kAlbedoScale = 255.0F;
    // Number of window regenerations so far (for tests and benchmarks).
    int regenerations() const { return regenerations_; }

private:
    // Reusable buffers (views of growing backing stores): regenerating a window
    // must not allocate and fault in tens of megabytes each time.
    enum Slot { kHeights, kScratch, kFeature, kWork, kGradX, kGradY, kCoarse, kFine, kCoarseUp, kSlots };
    cv::Mat buffer(int slot, cv::Size size, int type);
    cv::Mat buffer8(cv::Size size);
    void octave(cv::Mat& dst, double x0, double y0, double step, double cellM, std::uint32_t seed, float amplitude);
    void generate(double x0, double x1, double y0, double y1);
    void generateHeights(cv::Mat& h, double x0, double y0);
    void generateTexture(cv::Mat& shade, double x0, double y0);
    void composeTexture(const cv::Mat& k, const cv::Mat& fine, const cv::Mat& mix, const cv::Vec3f& second,
                        double x0, double y0);
    void paintDistractors(double x0, double y0);

    Surface surface_;
    SurfaceModel model_;
    std::uint32_t seed_;
    double distractors_;
    double texel_;
    std::vector<GroundCell> cells_;
    double x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0;
    cv::Mat heights_;   // CV_32F, 1 cm samples, rows along +y (view of a backing store)
    cv::Mat texture_;   // CV_8UC3 (view of textureBacking_)
    cv::Mat feature_;   // surface feature field at height resolution (ripples, stone mask)
    std::array<cv::Mat, kSlots> backing_;
    cv::Mat textureBacking_;
    int regenerations_ = 0;
};

// Hashed lattice noise octave added to `dst` (CV_32F): sample (i, j) is at
// world (x0 + (i + 0.5) * step, y0 + (j + 0.5) * step); lattice spacing cellM.
// `scratch` is working memory (reallocated only if its size differs).
void addNoiseOctave(cv::Mat& dst, double x0, double y0, double step, double cellM, std::uint32_t seed,
                    float amplitude, cv::Mat& scratch);
// Deterministic hash of integers to [0, 1).
double hashUnit(std::uint32_t seed, std::int64_t a, std::int64_t b);

}  // namespace activelight::sim
