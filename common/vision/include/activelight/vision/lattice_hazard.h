// Pathfinder (MFEX) style hazard rules on the lattice detector's per-dot height
// grid, made robust: isolated missing dots are interpolated, a robust ground
// plane absorbs slopes and rig pitch/roll, and every rule needs more than one
// dot of support.
#pragma once

#include "activelight/vision/detection.h"

#include <cstdint>
#include <string>
#include <vector>

namespace activelight::vision {

struct HazardParams {
    // Height units are metres for a metric grid, else row spacings.
    float heightThreshold = 0.065F;  // |height above the fitted plane| of a hazard dot
    float stepThreshold = 0.065F;    // height step between 8-connected neighbours
    float rangeThreshold = 0.10F;    // trimmed max-min of plane residuals
    float noiseFactor = 4.0F;        // per-dot threshold floor: noiseFactor * calibration noise
    int nearRows = 2;                // rows nearest the rover checked for missing dots
    int minMissingNear = 2;          // adjacent missing dots in a near row that alarm
    int minMissingCluster = 3;       // 8-connected missing dots anywhere that alarm
    int minHazardDots = 2;           // support a height/step/range finding needs
    bool fitPlane = true;            // false: compare against the median height only
    // The chance-cluster support also from the frame's own outlier rate
    // (its found dots beyond their height threshold outside the finding),
    // when that exceeds the calibration frames' (HazardGrid::outlierRate).
    bool frameOutlierRate = true;
    // With frameOutlierRate, a step finding's support also from the
    // frame's own steps: its found valid dots a step beyond their
    // threshold above or below a neighbour, outside the finding (on rough
    // ground far-row dots matched a fraction of a row off read such steps
    // all over the far rows while each stays within the height threshold).
    bool stepOutlierRate = true;
    // Height, step and max-min findings need two dots in neighbouring
    // columns on the same side of the plane (relief displaces neighbouring
    // beams together); false: any two neighbouring columns.
    bool reliefAcrossColumns = true;
};

// One frame's grid. `valid` marks dots that were reliably seen during
// calibration; others are never evidence. `u`, `v` locate each dot on the
// ground for the plane fit (rover-frame metres, or column/row indices).
struct HazardGrid {
    int rows = 0;
    int cols = 0;
    std::vector<float> height;
    std::vector<DotState> state;
    std::vector<std::uint8_t> valid;
    std::vector<float> u;
    std::vector<float> v;
    std::vector<float> noise;  // per-dot height noise (same unit), may be empty
    // Missing dots whose place is still lit (spots piled up on a face too
    // close to resolve), may be empty. They need twice the cluster size and
    // two rows to alarm, and alarm as positive.
    std::vector<std::uint8_t> lit;
    // 1 where the dot was found in nearly every calibration frame; a height,
    // step or max-min finding needs one such dot (may be empty: all are).
    std::vector<std::uint8_t> reliable;
    // Fraction of the found dots of flat-ground frames (the calibration
    // frames) whose height exceeds their threshold: mismatches to stray
    // light, JPEG blocks or a neighbouring row. Where it is high, small
    // clusters of such dots arise by chance, so height, step and max-min
    // findings need more connected dots (chanceClusterSize); 0 = none.
    float outlierRate = 0.0F;
    // The frame is heavily block-coded: a column of 8-pixel blocks losing
    // its coefficients darkens a stripe of cells along one beam column, so
    // a cluster of missing dots alarms only where two of its rows hold two
    // or more of them (the shadow of relief spans neighbouring beams).
    bool blockCoded = false;
    // 1 where the dot was matched to a peak beside its epipolar line and
    // more than half a row spacing along it from its place (another spot
    // than its own: ground texture, a stone, a JPEG block), may be empty.
    // Such dots are no evidence (their `valid` is 0; `height` holds what
    // the match would read), but they are mismatches of the frame all the
    // same: they count among its found dots, and among its outliers where
    // that height is beyond their threshold (HazardParams::frameOutlierRate),
    // except those in or beside a finding (relief splits and smears spots
    // at its edges).
    std::vector<std::uint8_t> offLine;
};

// Smallest cluster size (at least `minDots`) whose expected number of
// chance occurrences in a frame of `dots` found dots, each an outlier
// independently with probability `outlierRate`, is below 1 %: dots x
// (8-connected shapes of k cells per cell) x rate^k.
int chanceClusterSize(float outlierRate, int dots, int minDots);

struct HazardResult {
    bool obstacle = false;
    ObstacleKind kind = ObstacleKind::None;
    bool strong = false;                // evidence well beyond the thresholds
    float score = 0.0F;                 // largest exceedance over its threshold (1 = at threshold)
    std::string rule;                   // which rule fired first: "missing_near", "missing_cluster", "height", "step", "range"
    std::vector<std::uint8_t> hazard;   // per dot, 1 = part of the obstacle
    std::vector<float> residual;        // height above the fitted plane (0 where missing)
    float planeA = 0.0F;                // plane: height = a + b*u + c*v
    float planeB = 0.0F;
    float planeC = 0.0F;
};

// Estimates isolated missing dots (opposite neighbours found, heights
// consistent within `consistency`) as the neighbours' mean, marking them
// Interpolated; other missing dots stay Missing and count as evidence.
void interpolateMissing(HazardGrid& grid, float consistency);

HazardResult evaluateHazards(const HazardGrid& grid, const HazardParams& params);

}  // namespace activelight::vision
