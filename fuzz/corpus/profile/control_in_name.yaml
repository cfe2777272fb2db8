format: activelight-profile
version: 1
name: "a\x01b"
detectors: {}
