# Grass: green ground far from the laser's hue; the learned hue histogram
# separates them best. Uneven ground shakes the rig more.
format: activelight-profile
version: 1
name: grass
description: Grass; green ground, uneven
detectors:
  # camshift keeps its contrast segmentation: the learned histogram's fixed
  # floors lose the pattern on 10 of the 28 grass clips (docs/results.md).
  camshift:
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
