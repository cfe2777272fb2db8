// Builds the laser/camera rig (beam grid and camera intrinsics/pose) from the
// scenario's mounting parameters, in the vision::RigCalibration conventions.
#pragma once

#include "activelight/sim/scenario.h"
#include "activelight/vision/rig_calibration.h"

namespace activelight::sim {

// The rig at the given image size. Beam directions follow a diffraction
// grating: equally spaced direction cosines about the laser's central beam,
// which is pitched down to the pattern centre; row 0 is nearest the rover,
// column 0 leftmost (+y). The camera's default pitch aims at the pattern
// centre and its default focal length makes the flat-ground pattern fill
// about 85% of the image width (or 80% of its height, whichever is smaller).
vision::RigCalibration buildRig(const RigParams& params, int width, int height);

// Flat-ground (z = 0) hit point of a beam from the rig's laser, rover frame.
// Returns false when the beam does not descend.
bool flatGroundHit(const vision::RigCalibration& rig, int beam, cv::Vec3d& point);

}  // namespace activelight::sim
