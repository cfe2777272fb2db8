# Grass: green ground far from the laser's hue; the learned hue histogram
# separates them best. Uneven ground shakes the rig more.
format: activelight-profile
version: 1
name: grass
description: Grass; green ground, uneven
detectors:
  camshift:
    segment.method: backproject
    vibration.max_shift: 0.18
  template:
    segment.method: backproject
    vibration.max_shift: 0.18
  boundary:
    segment.method: backproject
    vibration.max_shift: 0.18
  flow:
    segment.method: backproject
    vibration.max_shift: 0.18
