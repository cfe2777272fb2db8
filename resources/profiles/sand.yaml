# Sand: orange-red ground close to the laser's hue and bright in daylight;
# a narrow hue window, high saturation floor and the learned ratio histogram.
format: activelight-profile
version: 1
name: sand
description: Sand; reddish bright ground close to the laser's hue
detectors:
  # camshift keeps its contrast segmentation: the narrow hue window and high
  # floors fail on 10 of 28 sand clips (docs/results.md).
  camshift:
    segment.method: contrast
  template:
    segment.method: backproject
    segment.hsv.hue_low: 170
    segment.hsv.hue_high: 6
    segment.hsv.sat_min: 130
    segment.hsv.val_min: 140
    segment.backproject.threshold: 150
  boundary:
    segment.method: adaptive
    segment.adaptive.block_size: 15
    segment.adaptive.c: 40.0
  flow:
    segment.method: backproject
    segment.hsv.hue_low: 170
    segment.hsv.hue_high: 6
    segment.hsv.sat_min: 130
    segment.hsv.val_min: 140
    segment.backproject.threshold: 150
