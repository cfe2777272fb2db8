// The lattice detector on scenes rendered by the simulator (activelight_sim)
// under weak laser light: dusk and neon light on grass, where the first
// version alarmed on most clear frames (docs/lattice.md). Frames go through
// the camera's JPEG encoding, as in recorded clips; the rig calibration is
// the simulator's.
#include "rendered/rendered_run.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace activelight::vision {
namespace {

using rendered::Outcome;

Outcome runScenario(const std::string& name, int calibrationFrames, int frames, const ParamValues& params = {})
{
    rendered::RunOptions options;
    options.params = params;
    options.calibrationFrames = calibrationFrames;
    options.frames = frames;
    options.throughJpeg = true;
    options.rigCalibration = true;
    return rendered::run("lattice", std::string(ACTIVELIGHT_LATTICE_SCENARIOS_DIR) + "/" + name + ".yaml", options);
}

// A clear run: calibrated on its first ten frames, each of the next `frames`
// scored clear, at most `maxAlarms` of them flagged.
void expectQuietRun(const std::string& name, int frames, int maxAlarms)
{
    const Outcome run = runScenario(name, 10, frames);
    ASSERT_TRUE(run.calibrated) << name;
    EXPECT_EQ(run.clearFrames, frames) << name;
    EXPECT_LE(run.earlyAlarms, maxAlarms) << name << " over " << run.clearFrames << " clear frames";
}

// An obstacle run: calibrated on its first ten frames, the obstacle flagged
// within `frames` and at most `maxAlarms` of the clear frames before it flagged.
void expectFlaggedRun(const std::string& name, int frames, int maxAlarms)
{
    const Outcome run = runScenario(name, 10, frames);
    ASSERT_TRUE(run.calibrated) << name;
    EXPECT_LE(run.earlyAlarms, maxAlarms) << name << " over " << run.clearFrames << " clear frames";
    EXPECT_TRUE(run.hit) << name;
}

TEST(LatticeRendered, QuietOnGrassAtDuskAndUnderNeon)
{
    for (const char* name : {"none_grass_dusk", "none_grass_neon"}) {
        expectQuietRun(name, 30, 1);
    }
}

// Sand at dusk: in two frames the MeanShift window was pulled sideways by
// about half a column by the reddish ground, most dots fell between two
// columns, neither the robust refinement nor the alias check recovered
// them, and the dots missing from the near rows alarmed. Such frames are
// matched again from the previous frame's motion. (Two more frames here,
// whose far row was partly missing, were moved a row over by the re-match
// after a pitch jump before it required laser one row beyond the other end.)
TEST(LatticeRendered, QuietOnSandAtDuskWhenTheCoarseMotionSlipsSideways)
{
    expectQuietRun("none_sand_dusk", 31, 0);
}

// Grass at dusk at 2 km/h (the seed-1 matrix run): in frame 18 the
// MeanShift window is pulled about half a column (7 of 14 px) sideways;
// each column path then lies between two columns of spots and takes the
// edge of one or the other within its band, so 389 of 400 dots count as
// found (the retry from the previous motion does not fire) with heights
// scattered over +-15 cm, and the refinement stays balanced between them.
// The previous frame's motion puts far more laser under the dots: the
// frame is matched again from there.
TEST(LatticeRendered, QuietOnGrassAtDuskWhenTheMotionSlipsHalfAColumn)
{
    expectQuietRun("none_grass_dusk_2kmh", 31, 0);
}

// Sand at dusk at 8 km/h (the seed-1 matrix run): in frame 23 the refined
// motion is still 2.4 px sideways, where the alias one column over looks
// as good as the truth (both equally misaligned) and the alias check moved
// to it: the whole lattice a column right, the real column 0 unmatched,
// the edge column's 15 dots missing. Refined there, the alias is compared
// once more with the placement it replaced, which now shows clearly more
// laser.
TEST(LatticeRendered, QuietOnSandAtDuskWhenTheAliasCheckStartsMisaligned)
{
    expectQuietRun("none_sand_dusk_8kmh", 31, 0);
}

// Rough ground at 10 km/h: in frame 29 of the seed-1 run the rig pitches by
// 15.8 px (2.2 row spacings) in one frame and the pattern stretches; the
// coarse motion stopped one row short, every row was matched to its
// neighbour's spots, the near row's predictions fell on bare ground and its
// 20 missing dots alarmed. The frame is matched again one row over.
TEST(LatticeRendered, QuietOnRoughGroundThroughAPitchJumpOfTwoRows)
{
    expectQuietRun("none_mud_rock_dark_10kmh", 31, 0);
}

// The same run with the first estimate from 7 columns and re-matches beyond
// 0.35 px (vibration.coarse_columns, vibration.rematch_px), with weak
// matches counted as evidence (lattice.weak_no_evidence off; on, the
// default, frame 20's column 17 is read as weak matches and no finding
// follows with or without the re-match below). In frame 20 the
// pattern jumps by 0.8 row spacings; the common motion, whether refined from
// 7 columns or from every column, settles one row off (every row matched to
// its neighbour's spots) and the alias check moves it a row step back. That
// step carries the refinement's error at the alias it left, and a match
// there, 0.12 px from the refined motion, took column 17 a row off between
// column 16 and a correctly matched column 18: a step finding. Re-matched
// after the step wherever the refinement moves it by more than 0.1 px
// (vibration.alias_rematch_px), the frame finds all 400 dots (with the
// guard of vibration.coarse_trust_px on, as measured).
TEST(LatticeRendered, QuietOnRoughGroundThroughAPitchJumpWithAFirstEstimateFromSevenColumns)
{
    const ParamValues params{{"lattice.weak_no_evidence", false},
                             {"vibration.coarse_columns", std::int64_t{7}},
                             {"vibration.rematch_px", 0.35},
                             {"vibration.alias_rematch_px", 0.1},
                             {"vibration.coarse_trust_px", 3.0}};
    const Outcome run = runScenario("none_mud_rock_dark_10kmh", 10, 31, params);
    ASSERT_TRUE(run.calibrated);
    EXPECT_EQ(run.clearFrames, 31);
    EXPECT_EQ(run.earlyAlarms, 0);
}

// A cylinder on rough ground in the dark (the seed-3 matrix run, 4 km/h):
// in frame 10 beams (0, 9) and (0, 10) hit a stone 2 cm high on a face the
// camera does not see, two near dots go missing and the near-row rule
// alarmed ten frames before the cylinder (a miss). Every dot around the
// pair is found on the ground, so the pair is estimated from them; the
// cylinder is flagged from its first frame.
TEST(LatticeRendered, FlagsTheCylinderOnRoughGroundWithoutAnAlarmOnTwoHiddenNearDots)
{
    expectFlaggedRun("cylinder_mud_rock_dark_s3", 31, 0);
}

// Rough ground at dusk, 10 km/h, seed 3: in frame 40 the pattern lies
// 17-20 px (about two and a half row spacings) above the calibration pose
// and the coarse motion stops two rows short. The re-match one row over
// finds the rows again but leaves the whole near row missing, with the
// real near row's spots one row step beyond the far end: the check runs
// once more and the frame is matched where the pattern is (before, one
// re-match and the 20 missing near dots alarmed). Frame 33 still alarms.
TEST(LatticeRendered, QuietOnRoughGroundAtDuskWhenTheMotionIsTwoRowsShort)
{
    expectQuietRun("none_mud_rock_dusk_10kmh_s3", 31, 1);
}

// Rough ground in the dark at 10 km/h on another mounting (camera 0.57 m
// above the laser, k1 -0.11, vibration 1.41): in frame 13 the pattern lies
// about 40 px (4.7 row spacings) above the calibration pose and the coarse
// motion stops two rows short; the near row's predictions fall on bare
// ground. The far row, faint and stretched by the pitch in the calibration
// frames, has only 7 of its 18 valid dots found in 90 % of them, and fewer
// than half of those 7 showed laser one row beyond, so the re-match one row
// over did not run and the missing near dots alarmed. Beyond the far end
// every valid dot now counts (11 of 18 lit): matched twice a row over, the
// frame lies where the pattern is.
TEST(LatticeRendered, QuietOnRoughGroundWhenTheFarRowIsSeenInFewCalibrationFrames)
{
    expectQuietRun("none_mud_rock_dark_10kmh_v6528", 31, 0);
}

// Rough ground under neon light at 8 km/h on another mounting (vibration
// 1.98, rows 7 px apart): in frame 23 the pattern jumps up by 18 px in one
// frame and the coarse motion stops three rows short; the re-match one row
// over, run twice, left it a row short with the near row's dots missing.
// Each further move needs the same evidence (the near row lost, laser one
// row step beyond the far end, half an end row more reliable dots found),
// so the check runs until it no longer gains, up to a quarter of the rows.
TEST(LatticeRendered, QuietOnRoughGroundWhenTheMotionIsThreeRowsShort)
{
    expectQuietRun("none_mud_rock_neon_8kmh_v6488", 31, 0);
}

// Rough ground under neon light at 8 km/h with a weak laser (4 mW, sensor
// noise 1.78): none of the near row's dots is found in 90 % of the
// calibration frames, so in frame 14, where the motion stops a row short
// and the near row's predictions fall on bare ground, there was no
// reliable near dot to miss and the re-match one row over never ran; the
// four missing near dots alarmed. With the near row lost the row's valid
// dots count, weighted by their detection rates (and so does the gain).
TEST(LatticeRendered, QuietOnRoughGroundWhenNoNearDotIsReliable)
{
    expectQuietRun("none_mud_rock_neon_8kmh_v9953", 31, 0);
}

// Rough ground at dusk with a weak laser (3.1 mW, sensor noise 1.21): in
// frame 29 the pattern jumps 11 px towards the rover and the motion stops a
// row short; the near row's predictions fall on bare ground, but the
// matching takes texture peaks near 9.5 of the row's 18.9 expected dots
// (0.3-0.7 of their calibration peaks, where the row's spots read 0.85-2),
// so the row did not count as lost and its two missing dots alarmed. In
// the row-alias check a dot is on its spot only at half its calibration
// peak or more: the row is lost, and the match one row over puts half a
// near row more dots on their spots.
TEST(LatticeRendered, QuietOnRoughGroundWhenTextureLiesWhereTheNearRowWas)
{
    expectQuietRun("none_mud_rock_dusk_6kmh_v6553", 31, 0);
}

// Rough ground under neon light at 4 km/h (the seed-1 matrix run): the spot
// indexing of the calibration frames puts blocks of columns onto the beams
// one row over (chance peaks of the reddish soil between faint dots), and
// the live frames alarmed on 2-4-dot clusters where those blocks meet the
// rest (4 of 31 frames). With the rig given, such blocks lie a row step off
// the smooth field of the rig's projected beams and are moved onto it.
TEST(LatticeRendered, QuietOnRoughGroundUnderNeonWithBlocksOfColumnsIndexedARowOff)
{
    expectQuietRun("none_mud_rock_neon_4kmh", 31, 1);
}

TEST(LatticeRendered, FlagsTheBoxOnARoadAtDusk)
{
    expectFlaggedRun("box_road_dusk", 60, 1);
}

// A box indoors in the dark at JPEG quality 1 (the matrix's compression
// 100, seeds 1-3): the dots dissolve into 8x8 blocks, the match finds about
// half of them and takes a column's blocks for spots one to three rows off.
// The frames are recognised as heavily block-coded and judged by the light
// of the dots' cells: quiet until the box, and flagged by the cells its
// shadow darkens within its first two frames on seeds 1 and 2 (without the
// cell evidence: its fourth frame on both), on seed 3 in its third.
TEST(LatticeRendered, FlagsTheBoxAtJpegQualityOneByTheCellsItDarkens)
{
    struct Case {
        const char* name;
        int clearFrames;     // after the ten calibration frames, before the box
        int obstacleFrames;  // frames of the box the run may take
    };
    for (const Case c : {Case{"box_indoor_dark_c100_s1", 7, 2}, Case{"box_indoor_dark_c100_s2", 8, 2},
                         Case{"box_indoor_dark_c100_s3", 8, 3}}) {
        const Outcome run = runScenario(c.name, 10, c.clearFrames + c.obstacleFrames);
        ASSERT_TRUE(run.calibrated) << c.name;
        EXPECT_EQ(run.clearFrames, c.clearFrames) << c.name;
        EXPECT_EQ(run.earlyAlarms, 0) << c.name;
        EXPECT_TRUE(run.hit) << c.name << " within " << c.obstacleFrames << " box frames";
    }
}

// Grass under neon light at 8 km/h: the spots on the green stand out of the
// ground around them but a whole-frame threshold set by the grass and the
// red soil patches keeps about a quarter of them, the indexed lattice is a
// partial 6x17 one that the reference passes placed 17 px from the rig's
// pattern, and the calibration failed ("rig calibration does not match").
// The rig's pattern placed on the frames' spot evidence calibrates it.
TEST(LatticeRendered, CalibratesOnGrassUnderNeonWhereTheSpotIndexingFails)
{
    expectQuietRun("none_grass_neon_8kmh", 31, 1);
}

// A road in daylight: at the rig's dot positions about a third of the dots
// stand out of the grey ground between them (on a dark road all of them),
// too few to match the lattice frame by frame, while in the mean of the ten
// calibration frames more than half do (the ground moves between frames,
// the dots do not). The calibration failed ("too faint to match one frame
// at a time"); now the pattern is judged by groups of 3x3 dots against the
// calibration mean: quiet on the clear run, the box flagged (the seed-1
// matrix run in its fifth frame, 21; missed before).
TEST(LatticeRendered, QuietOnARoadInDaylightJudgedByGroupsOfDots)
{
    expectQuietRun("none_road_daylight", 31, 0);
}

TEST(LatticeRendered, FlagsTheBoxOnARoadInDaylightByTheLightItsDotsLose)
{
    expectFlaggedRun("box_road_daylight", 14, 0);
}

// A trench across the pattern on grass in daylight (3.6 mW laser, camera
// 0.48 m above it): the dots stand out only in the mean of the calibration
// frames. The trench takes light from blocks of dots wider than three by
// three, none of which fell far enough below its threshold on its own (a
// miss); blocks of 6x6 dots, with the frame's common deviation taken out,
// flag it in its fifth frame.
TEST(LatticeRendered, FlagsATrenchOnGrassInDaylightByTheLightOfLargerGroups)
{
    expectFlaggedRun("trench_grass_daylight", 13, 0);
}

// A cylinder on grass in daylight (a development run of the varied
// mountings, 5 km/h): the dots stand out only in the mean of the
// calibration frames. The beams on the cylinder's face move 10-75 px
// nearer along their columns, onto other dots' places, and come back
// brighter than the ground's (the face takes them at near-normal
// incidence): over the beams on it the deviation from the calibration mean
// averages +0.5 and +1.1 spreads in frames 20 and 21, and light lost alone
// was at most 1.27 times its threshold, in one frame (a miss). Blocks of 6x6 dots judged on light gained flag it
// from frame 19, its third frame.
TEST(LatticeRendered, FlagsACylinderOnGrassInDaylightByTheLightItsDotsGain)
{
    const Outcome run = runScenario("cylinder_grass_daylight", 10, 15);
    ASSERT_TRUE(run.calibrated);
    EXPECT_EQ(run.earlyAlarms, 0) << " over " << run.clearFrames << " clear frames";
    EXPECT_TRUE(run.hit);
    // Judged on light lost alone the cylinder is not seen.
    const Outcome lostOnly = runScenario("cylinder_grass_daylight", 10, 15, {{"lattice.weak_light_gained", false}});
    ASSERT_TRUE(lostOnly.calibrated);
    EXPECT_FALSE(lostOnly.hit);
}

}  // namespace
}  // namespace activelight::vision
