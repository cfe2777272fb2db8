format: activelight-profile
version: 1
name: sable
description: désert, Latin-1
detectors:
  boundary:
    segment.method: adaptive
