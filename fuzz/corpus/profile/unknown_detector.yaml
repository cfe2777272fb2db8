format: activelight-profile
version: 1
name: x
detectors:
  nosuch: {a: 1}
