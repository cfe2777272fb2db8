# Indoor floor, lights low or off (the thesis' default test condition): the
# laser is by far the brightest red; the detectors' defaults apply.
format: activelight-profile
version: 1
name: indoor
description: Indoor floor, dark or dim lighting (the thesis' default test condition)
detectors:
  camshift:
    segment.method: contrast
  template:
    segment.method: rgb
  boundary:
    segment.method: threshold
    segment.threshold.auto: true
  flow:
    segment.method: rgb
