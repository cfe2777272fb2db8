{format: activelight-profile, version: 1, name: "quoted \u00e9 name", description: "tab\there", detectors: {boundary: {segment.method: adaptive, segment.adaptive.c: 2.5e1}}}
