# Asphalt or concrete in daylight: grey, low-saturation ground that can be
# bright, so brightness alone does not separate the laser; colour does.
format: activelight-profile
version: 1
name: road
description: Asphalt or concrete, daylight; grey bright ground
detectors:
  camshift:
    segment.method: hsv
    segment.hsv.sat_min: 110
    segment.hsv.val_min: 120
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
