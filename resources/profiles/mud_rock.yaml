# Mud and rock: dark brown rough ground, strong vibration, scattered small
# stones; the pattern must stay deformed for two frames before a stop.
format: activelight-profile
version: 1
name: mud_rock
description: Mud and rock; dark rough ground, strong vibration
detectors:
  # camshift keeps its contrast segmentation (hsv floors fail on 5 of 28
  # mud_rock clips, docs/results.md).
  camshift:
    vibration.max_shift: 0.25
    detector.persistence: 2
  template:
    segment.method: hsv
    segment.hsv.sat_min: 100
    vibration.max_shift: 0.25
    detector.persistence: 2
  boundary:
    segment.method: hsv
    segment.hsv.sat_min: 100
    vibration.max_shift: 0.25
    detector.persistence: 2
  flow:
    segment.method: hsv
    segment.hsv.sat_min: 100
    vibration.max_shift: 0.25
    detector.persistence: 2
