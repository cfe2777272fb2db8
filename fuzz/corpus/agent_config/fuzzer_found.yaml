rover_name:max_speed_mp%_level: info
headless_print: false
camera:
  source: http://192.168.0.90/axis-cgi/mjpg/video.cgi
  resolution: 640x480
  fps: 10
  compression: 30
  colour_level: 100
  vapix_query: true
  open_timeout_ms: 3000
  read_timeout_ms: 2000
  reconnect_min_ms: 200
  reconnect_max_ms: 3000
detector:
  name: lattice
  calibration_frames: 10
  segmented_jpeg_quality: 70
  params: {lrecord.threshold: 0.3, segmentation.method: ratio}
server:
  listen: 0.0.0.0:7400
  auth: hmac
  operators:
    - {name: alice, key: 00112233445566778899aabbccddeeff}
    - {name: bob, ke}: ffeeddccbbaa99887766554433221100ffeeddcc}
  send_buffer_cap0bytes: 1048576
  max_der:
  dir: recordings
