// Internal to the lattice detector: its parameter descriptors and the typed
// settings parsed from validated values.
#pragma once

#include "activelight/vision/lattice_hazard.h"
#include "activelight/vision/params.h"
#include "lattice_model.h"

#include <string>
#include <vector>

namespace activelight::vision {

struct LatticeSettings {
    int rows = 20;
    int cols = 20;
    int window = 0;
    bool raisedTowardNear = true;
    bool confirmWeak = true;
    // A weak pattern's blocks of dots are judged on light gained as well as
    // on light lost (judgeWeakFrame).
    bool weakLightGained = true;
    bool refine = true;
    // A placement with clearly less laser under the dots than the previous
    // frame's motion is matched again from that motion.
    bool previousCheck = true;
    // A motion a row off is also recognised by an end row matched more than
    // half a row spacing off its spots (not only by one left missing);
    // false in the calibration passes.
    bool displacedEndRows = true;
    // With displacedEndRows, the row-alias check counts a dot on its spot
    // only where its matched peak reaches this fraction of its calibration
    // peak (ground texture at an aliased end row is matched at its
    // place, weaker than the laser; 0 = any matched peak).
    float aliasSpotStrength = 0.5F;
    // A found dot whose matched peak is no stronger than the stray peaks the
    // calibration frames showed near it at this rate per frame
    // (DotModel::strayLevel) is reported as DotState::Weak: matched, its
    // height no measurement; the hazard rules see it as found. 0 = off.
    float weakMatchRate = 0.01F;
    // Such a match is still a measurement where the previous frame matched
    // the dot at the same place (LatticeDetector::weakMatches).
    bool weakMatchPersistence = true;
    // With weakMatchPersistence, the first frame after calibration, which
    // has no previous frame, is judged against the reference positions (the
    // calibration frames' mean places): a weak-strength match within 3x its
    // calibration scatter of its reference, after the frame's motion, is
    // kept. Off: every weak-strength match of that frame is weak.
    bool weakFirstFromReference = true;
    // Weak matches are no evidence for the hazard rules either (neither a
    // height nor a missing dot); off: the rules see them as found.
    bool weakNoEvidence = true;
    // With weakNoEvidence, a weak match is still evidence where a found
    // (not weak) dot among its 8 neighbours reads a height on the same side
    // of the ground beyond this fraction of its height threshold: the face
    // of an obstacle displaces neighbouring spots together, a few of them
    // too faint to vouch for. 0 = weak matches are never evidence.
    float weakSupport = 1.0F;
    // With a rig calibration, references off the field of the rig's
    // projected beams by about a row spacing (blocks of columns indexed a
    // row off) are moved onto it between the reference passes.
    bool referencesFromRig = true;
    // With a rig: the spot indexing's links also voted over every
    // calibration frame's own indexing, and that lattice kept where clearly
    // more of its references end on the rig's beams (off: right by the
    // beams on rough ground, but it raises the matrix's false alarms;
    // docs/lattice.md "Reference identities voted over the calibration
    // frames").
    bool voteIdentities = false;
    // A dot matched to a peak beside its epipolar line (further off it than
    // kBesideLineSigmas x the flat-ground scatter across it) and more than
    // half a row spacing along it from its place is no evidence (heightGrid).
    bool besideLineNoEvidence = true;
    // Metric mode: runs of spots stacked on a vertical face are counted
    // onto consecutive rows after the final match (matchFaces).
    bool faceMatch = true;
    // Metric mode: missing dots from a column's near end row up to a dot
    // found on the ground set the distance only where no other hazard dot
    // does (describeHazard).
    bool distanceBeyondGround = true;
    // With the refinement: columns (spread evenly, see coarseColumn) matched
    // at the coarse motion whose refined motion places the first match of
    // every column (matchWithMotion); 0 = every column matched at the coarse
    // motion. Off in the calibration passes. Off by default: 4 saves a fifth
    // of the instructions but moves marginal frames' answers
    // (docs/lattice.md "Speed: ninth round").
    int coarseColumns = 0;
    // A refined motion that moves the match's motion by more than this
    // (translation or deformation, motionChange) is matched again
    // (refineWithMatch, live frames); the calibration passes keep
    // kRematchPx. Lower puts the last match nearer the final motion at the
    // cost of more re-matches (docs/lattice.md "Speed: ninth round").
    float rematchPx = 0.75F;
    // With coarseColumns: the first match of every column is made at the
    // few columns' refined motion where that moves the coarse motion by
    // more than this (0 = always).
    float coarseRematchPx = 0.75F;
    // After a move of the common motion by a lattice step (the alias
    // checks): the re-match distance of the refinement at the new motion
    // (refineWithMatch), this or rematchPx, whichever is smaller; the
    // calibration passes keep kRematchPx.
    float aliasRematchPx = 0.75F;
    // With coarseColumns: where the refinement of the first match of every
    // column (made at the few columns' motion) moves that motion by more
    // than this, the few columns' motion is not trusted and the frame is
    // matched as without them: every column at the coarse motion, the
    // re-matches beyond kRematchPx (0 = always trusted).
    float coarseTrustPx = 0.0F;
    float robustScalePx = 1.0F;
    float deformPx = 0.0F;  // prior size of the common motion's linear deformation (0 = translation)
    // Prior size of a deformation the calibration fits in its frames and
    // keeps where that finds clearly more dots; live frames of such a
    // calibration try it where the translation leaves reliable dots off
    // their spots, kept only where it puts clearly more of them on their
    // spots (0 = translation only).
    float deformTrialPx = 0.0F;
    std::string method = "meanshift";
    MatchParams match;
    HazardParams metric;  // thresholds in metres (calibrated rig)
    HazardParams uncalibrated;  // thresholds in row spacings (no rig)
};

std::vector<ParamDescriptor> latticeDescriptors();

// `values` must hold every descriptor's name with a validated value.
LatticeSettings parseLatticeSettings(const ParamValues& values);

}  // namespace activelight::vision
