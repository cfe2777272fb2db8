format: activelight-profile
version: 1
name: x
detectors:
  camshift:
    segment.hsv.sat_min: 999
    segment.method: laser
