# Asphalt or concrete in daylight: grey, low-saturation ground that can be
# bright, so brightness alone does not separate the laser; colour does.
format: activelight-profile
version: 1
name: road
description: Asphalt or concrete, daylight; grey bright ground
detectors:
  # camshift keeps its contrast segmentation: these floors fail on all 11
  # daylight and neon road clips (docs/results.md); contrast needs no floors.
  camshift:
    segment.method: contrast
  template:
    segment.method: hsv
    segment.hsv.sat_min: 110
    segment.hsv.val_min: 120
  boundary:
    segment.method: rgb
    segment.rgb.u: 1.8
    segment.rgb.v: 1.8
    segment.rgb.min_red: 120
  flow:
    segment.method: hsv
    segment.hsv.sat_min: 110
    segment.hsv.val_min: 120
