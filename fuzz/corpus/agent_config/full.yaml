rover_name: merlin-2
log_level: info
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
  params: {lattice.threshold: 0.3, segmentation.method: ratio}
server:
  listen: 0.0.0.0:7400
  auth: hmac
  operators:
    - {name: alice, key: 00112233445566778899aabbccddeeff}
    - {name: bob, key: ffeeddccbbaa99887766554433221100ffeeddcc}
  send_buffer_cap_bytes: 1048576
  max_connections: 8
  status_period_ms: 1000
merlin:
  device: /dev/ttyS0
  baud: 115200
  send_rate_hz: 20
  telemetry_timeout_ms: 500
  reconnect_ms: 500
safety:
  deadman_ms: 250
  camera_timeout_ms: 1000
  max_speed_mps: 0.8
  max_reverse_mps: 0.3
  max_steering_rad: 0.5
  require_detector: true
  ultrasonic_stop_m: 0.4
recorder:
  dir: recordings
