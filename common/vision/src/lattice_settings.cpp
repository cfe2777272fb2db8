// Tunable parameters of the lattice detector: descriptors and typed settings.
#include "lattice_settings.h"

namespace activelight::vision {

namespace {

ParamDescriptor number(std::string name, std::string group, std::string label, double min,
                       double max, double step, std::string unit, double value, std::string help)
{
    return ParamDescriptor{std::move(name), std::move(group), std::move(label), ParamType::Double, min, max,
                           step, std::move(unit), value, {}, std::move(help)};
}

ParamDescriptor integer(std::string name, std::string group, std::string label, int min, int max,
                        int value, std::string help)
{
    return ParamDescriptor{std::move(name), std::move(group), std::move(label), ParamType::Int, static_cast<double>(min),
                           static_cast<double>(max), 1.0, "", static_cast<std::int64_t>(value), {}, std::move(help)};
}

ParamDescriptor flag(std::string name, std::string group, std::string label, bool value, std::string help)
{
    return ParamDescriptor{std::move(name), std::move(group), std::move(label), ParamType::Bool, 0.0, 1.0, 1.0, "",
                           value, {}, std::move(help)};
}

ParamDescriptor choice(std::string name, std::string group, std::string label, std::vector<std::string> choices,
                       std::string value, std::string help)
{
    return ParamDescriptor{std::move(name), std::move(group), std::move(label), ParamType::Enum, 0.0, 0.0, 1.0, "",
                           std::move(value), std::move(choices), std::move(help)};
}

}  // namespace

std::vector<ParamDescriptor> latticeDescriptors()
{
    const std::string L = "Lattice";
    const std::string V = "Vibration";
    return {
        integer("lattice.rows", L, "Pattern rows", 2, 40, 20, "Dot rows of the pattern when no rig calibration is given (next calibration)"),
        integer("lattice.cols", L, "Pattern columns", 2, 40, 20, "Dot columns of the pattern when no rig calibration is given (next calibration)"),
        number("lattice.spot_threshold", L, "Spot threshold", 0.05, 1.0, 0.05, "", 0.3, "A spot must score this fraction of its calibration peak"),
        integer("lattice.window", L, "Centroid window", 0, 5, 0, "Half size of the centroid window in pixels; 0 = from the dot spacing"),
        number("lattice.alias_spot_strength", L, "Row alias: spot strength", 0.0, 1.0, 0.05, "", 0.5, "The check for a motion a whole row off counts a dot on its own spot only where its matched peak reaches this fraction of its calibration peak (ground texture matched where an aliased end row lies is weaker than the laser; 0 = any matched peak)"),
        number("lattice.weak_match_rate", L, "Weak match: stray rate", 0.0, 0.5, 0.005, "", 0.01, "A found dot whose matched peak is no stronger than the stray peaks of the ground the calibration frames showed within a row of it at this rate per dot and frame carries no height (state weak: matched, its place kept, its height no measurement; the hazard rules see it as before); 0 = every found dot carries its height (next calibration)"),
        flag("lattice.weak_match_persistence", L, "Weak match: kept where it stays", true, "A match no stronger than the ground's stray peaks still carries its height where the previous frame matched the dot at the same place (within three times its calibration scatter): a spot stays with the pattern while the ground's texture moves under it"),
        flag("lattice.weak_first_from_reference", L, "Weak match: first frame against the reference", true, "With weak_match_persistence, the first frame after calibration (no previous frame) keeps a weak-strength match where it lies within three times its calibration scatter of its reference place after the frame's motion, where the calibration frames saw the spot; off: every such match of that frame is weak"),
        flag("lattice.weak_no_evidence", L, "Weak matches are no evidence", true, "The hazard rules also leave weak matches out (neither a height nor a missing dot); off: they judge them as found dots, as without weak matches, and only the reported state and height change"),
        number("lattice.weak_support", L, "Weak match: evidence beside a found deviation", 0.0, 2.0, 0.05, "", 1.0, "With weak_no_evidence, a weak match is still evidence where a found (not weak) dot among its 8 neighbours reads a height on the same side of the ground beyond this fraction of its height threshold; 0 = weak matches are never evidence"),
        number("lattice.max_shift_rows", L, "Largest shift", 0.5, 10.0, 0.5, "rows", 4.0, "Largest shift of a dot along its epipolar line, in row spacings"),
        number("lattice.height_threshold", L, "Height threshold", 0.01, 0.5, 0.005, "m", 0.065, "Height above the fitted ground plane that makes a dot a hazard (calibrated rig)"),
        number("lattice.step_threshold", L, "Step threshold", 0.01, 0.5, 0.005, "m", 0.065, "Height step between neighbouring dots that is a hazard (calibrated rig)"),
        number("lattice.range_threshold", L, "Max-min threshold", 0.02, 1.0, 0.01, "m", 0.10, "Spread of heights over the grid that is a hazard (calibrated rig)"),
        number("lattice.height_threshold_rows", L, "Height threshold (uncalibrated)", 0.05, 5.0, 0.05, "rows", 0.6, "As height_threshold, in row spacings, without a rig calibration"),
        number("lattice.step_threshold_rows", L, "Step threshold (uncalibrated)", 0.05, 5.0, 0.05, "rows", 0.6, "As step_threshold, in row spacings, without a rig calibration"),
        number("lattice.range_threshold_rows", L, "Max-min threshold (uncalibrated)", 0.1, 10.0, 0.05, "rows", 1.0, "As range_threshold, in row spacings, without a rig calibration"),
        number("lattice.noise_factor", L, "Noise factor", 1.0, 20.0, 0.5, "", 5.0, "Per-dot thresholds are at least this many times the dot's calibration noise"),
        integer("lattice.near_rows", L, "Near rows", 0, 10, 2, "Rows nearest the rover in which missing dots alarm"),
        integer("lattice.min_missing_near", L, "Missing near dots", 1, 20, 2, "Adjacent missing dots in a near row that alarm"),
        integer("lattice.min_missing_cluster", L, "Missing cluster", 1, 100, 3, "Connected missing dots anywhere that alarm"),
        integer("lattice.min_hazard_dots", L, "Hazard support", 1, 20, 2, "Connected dots a height or step finding needs"),
        flag("lattice.follow_runs", L, "Follow displaced runs", false, "Matching: a dot displaced like its neighbour on the column is cheap (right heights on extended relief, more false alarms on textured ground)"),
        flag("lattice.frame_outlier_rate", L, "Frame's own outlier rate", true, "Height, step and max-min findings need as many connected dots as chance clusters of the frame's own outliers (outside the finding) make unlikely, when those are more than the calibration frames showed"),
        flag("lattice.step_outlier_rate", L, "Frame's own steps", true, "With the frame's own outlier rate: a step finding needs as many connected dots as chance clusters of the frame's own steps (found dots beyond their step threshold outside the finding) make unlikely"),
        flag("lattice.relief_across_columns", L, "Relief across columns", true, "Height, step and max-min findings need two dots in neighbouring columns displaced the same way (relief displaces neighbouring beams together; a column slid onto stray light does not)"),
        flag("lattice.beside_line", L, "Matches beside the line are no evidence", true, "A dot matched to a peak further off its epipolar line than three times the scatter flat-ground spots show across it, and more than half a row spacing along it from its place (ground texture, a stone or a block beside the line, taken where the dot's own spot was too faint), is neither a height nor a missing dot; it counts among the frame's outliers"),
        flag("lattice.face_match", L, "Count spots stacked on a face", true, "With a rig calibration, after the match: where a column holds a run of at least three consecutive spots, each where its beam meets a vertical face at the range the one before gave, and the match left one of them over, the run's rows take those spots in order (the beams striking a face stack closer than the ground rows; matched one by one, each dot takes a farther beam's spot)"),
        flag("lattice.distance_beyond_ground", L, "Distance not from lost near dots before ground", true, "With a rig calibration, the reported distance: missing dots from a column's near end row up to a dot found on the ground (no edge the beams fall off; a lattice shifted a row onto the nearer spots by a far face) set the distance only where no other dot of the hazard gives one (detection unchanged)"),
        flag("lattice.references_from_rig", L, "Check references against the rig", true, "With a rig calibration, reference dots off the smooth field of the projected beams by a row spacing or so (blocks of columns indexed a row off) take the fitted projection as candidate for the next reference pass (next calibration)"),
        flag("lattice.vote_identities", L, "Vote identities over the calibration frames", false, "With a rig calibration: the links between neighbouring spots of the indexed frame are also voted over every calibration frame's own indexing (a link changes where the frames and the rig's geometry agree), and that lattice is kept where clearly more of its references end on the rig's beams (next calibration)"),
        flag("lattice.fit_plane", L, "Fit ground plane", true, "Judge heights against a robust ground plane (slopes and rig pitch do not alarm)"),
        flag("lattice.weak_light_gained", L, "Weak pattern: light gained", true, "On a weak pattern (dots seen only in the mean of the calibration frames) blocks of 3x3 and 6x6 dots are also judged on light gained against the calibration mean (each dot's deviation capped at 3 spreads; thresholds from the calibration frames held out), not only on light lost: a face turned to the laser brightens its spots"),
        flag("lattice.confirm_weak", L, "Confirm weak evidence", true, "Evidence just above threshold must persist for two frames; strong evidence alarms at once"),
        choice("lattice.height_sign", L, "Raised dots move", {"toward_near", "toward_far"}, "toward_near", "Without a rig calibration: image direction of a rising surface (laser below camera: toward_near)"),
        choice("vibration.method", V, "Coarse motion", {"meanshift", "phase", "previous", "none"}, "meanshift", "Coarse common shift of the pattern before matching"),
        flag("vibration.refine", V, "Robust refinement", true, "Refine the common shift by a robust fit over the matched dots"),
        flag("vibration.previous_check", V, "Check against the previous motion", true, "A frame whose placement puts clearly less laser under the dots than the previous frame's motion is matched again from that motion (a coarse motion about half a column off finds most dots at the edges of the path bands)"),
        integer("vibration.coarse_columns", V, "Columns of the first estimate", 0, 40, 0, "With the robust refinement: this many columns, spread evenly over the pattern, are matched at the coarse motion, and the motion refined from their dots places the first match of every column where it moves the coarse motion by more than coarse_rematch_px (0.75 px) (4 of 20: about a fifth fewer instructions per frame, marginal frames answered differently); 0 = every column matched at the coarse motion"),
        number("vibration.rematch_px", V, "Re-match distance", 0.05, 5.0, 0.05, "px", 0.75, "Live frames: a refined common motion that moves the matched one by more than this (translation, or the deformation at the pattern's RMS radius) is matched again, once more at most (lower: the last match nearer the final motion, more re-matches and instructions; the calibration passes use 0.75)"),
        number("vibration.coarse_rematch_px", V, "First estimate's distance", 0.0, 5.0, 0.05, "px", 0.75, "With coarse_columns: the first match of every column is made at the few columns' refined motion where that moves the coarse motion by more than this, else at the coarse motion (0 = always at the refined motion; the number of matches does not change)"),
        number("vibration.alias_rematch_px", V, "Re-match distance after an alias move", 0.05, 5.0, 0.05, "px", 0.75, "Live frames: after the alias checks move the common motion by a lattice step, the refined motion is matched again where it moves the stepped one by more than this, once more at most (the stepped motion carries the refinement's error at the alias it left)"),
        number("vibration.coarse_trust_px", V, "First estimate's trust", 0.0, 20.0, 0.05, "px", 0.0, "With coarse_columns: where the refinement of the first match of every column, made at the few columns' motion, moves it by more than this, the frame is matched as without the few columns: every column at the coarse motion, re-matched beyond 0.75 px (0 = off)"),
        number("vibration.robust_scale_px", V, "Robust scale", 0.2, 10.0, 0.1, "px", 1.0, "Residual at which a dot's pull on the common shift is halved"),
        number("vibration.deform_px", V, "Deformation prior", 0.0, 10.0, 0.1, "px", 0.0, "Prior size of the pitch/roll deformation of the pattern (displacement at the pattern's RMS radius) in the robust fit; 0 = translation only"),
        number("vibration.deform_trial_px", V, "Deformation trial", 0.0, 10.0, 0.1, "px", 0.0, "With a translation-only fit (deform_px 0): prior size of a pitch/roll deformation that the calibration fits in its frames and keeps when that finds at least half a row more dots per frame; live frames of such a calibration then try it where the translation leaves reliable dots off their spots, kept only where it puts at least half a row more of them on their spots and loses none; 0 = translation only (next calibration)"),
    };
}


LatticeSettings parseLatticeSettings(const ParamValues& v)
{
    LatticeSettings s;
    auto d = [&](const char* k) { return static_cast<float>(asDouble(v.at(k))); };
    auto i = [&](const char* k) { return static_cast<int>(asInt(v.at(k))); };
    s.rows = i("lattice.rows");
    s.cols = i("lattice.cols");
    s.window = i("lattice.window");
    s.raisedTowardNear = asString(v.at("lattice.height_sign")) == "toward_near";
    s.confirmWeak = asBool(v.at("lattice.confirm_weak"));
    s.weakLightGained = asBool(v.at("lattice.weak_light_gained"));
    s.refine = asBool(v.at("vibration.refine"));
    s.coarseColumns = i("vibration.coarse_columns");
    s.rematchPx = d("vibration.rematch_px");
    s.coarseRematchPx = d("vibration.coarse_rematch_px");
    s.aliasRematchPx = d("vibration.alias_rematch_px");
    s.coarseTrustPx = d("vibration.coarse_trust_px");
    s.previousCheck = asBool(v.at("vibration.previous_check"));
    s.referencesFromRig = asBool(v.at("lattice.references_from_rig"));
    s.voteIdentities = asBool(v.at("lattice.vote_identities"));
    s.besideLineNoEvidence = asBool(v.at("lattice.beside_line"));
    s.aliasSpotStrength = d("lattice.alias_spot_strength");
    s.weakMatchRate = d("lattice.weak_match_rate");
    s.weakMatchPersistence = asBool(v.at("lattice.weak_match_persistence"));
    s.weakFirstFromReference = asBool(v.at("lattice.weak_first_from_reference"));
    s.weakNoEvidence = asBool(v.at("lattice.weak_no_evidence"));
    s.weakSupport = d("lattice.weak_support");
    s.faceMatch = asBool(v.at("lattice.face_match"));
    s.distanceBeyondGround = asBool(v.at("lattice.distance_beyond_ground"));
    s.robustScalePx = d("vibration.robust_scale_px");
    s.deformPx = d("vibration.deform_px");
    s.deformTrialPx = d("vibration.deform_trial_px");
    s.method = asString(v.at("vibration.method"));
    s.match.spotThreshold = d("lattice.spot_threshold");
    s.match.maxShiftRows = d("lattice.max_shift_rows");
    s.match.followRuns = asBool(v.at("lattice.follow_runs"));
    HazardParams common;
    common.noiseFactor = d("lattice.noise_factor");
    common.nearRows = i("lattice.near_rows");
    common.minMissingNear = i("lattice.min_missing_near");
    common.minMissingCluster = i("lattice.min_missing_cluster");
    common.minHazardDots = i("lattice.min_hazard_dots");
    common.fitPlane = asBool(v.at("lattice.fit_plane"));
    common.frameOutlierRate = asBool(v.at("lattice.frame_outlier_rate"));
    common.stepOutlierRate = asBool(v.at("lattice.step_outlier_rate"));
    common.reliefAcrossColumns = asBool(v.at("lattice.relief_across_columns"));
    s.metric = common;
    s.metric.heightThreshold = d("lattice.height_threshold");
    s.metric.stepThreshold = d("lattice.step_threshold");
    s.metric.rangeThreshold = d("lattice.range_threshold");
    s.uncalibrated = common;
    s.uncalibrated.heightThreshold = d("lattice.height_threshold_rows");
    s.uncalibrated.stepThreshold = d("lattice.step_threshold_rows");
    s.uncalibrated.rangeThreshold = d("lattice.range_threshold_rows");
    return s;
}

}  // namespace activelight::vision
