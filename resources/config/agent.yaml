# activelight-agent configuration (documented in docs/agent.md).
# Every key is optional; unknown keys are errors. This file is the loopback
# development default: the built-in simulator, no authentication.

rover_name: merlin
log_level: info            # trace, debug, info, warn, error, off
headless_print: false      # one line per detection on stdout

camera:
  # http://HOST/axis-cgi/mjpg/video.cgi (Axis 212; user:password@HOST for
  # basic/digest auth), a video file, a clip folder, /dev/videoN, or sim://NAME.
  source: sim://demo
  resolution: 320x240      # 320x240, 640x480, 1024x768 (Axis 212)
  fps: 5                   # 1-30
  compression: 30          # 0-100, Axis compression (higher = smaller JPEG)
  colour_level: 100        # 0-100
  vapix_query: true        # append resolution/fps/compression/color to Axis URLs
  as_fast_as_possible: false  # files and clips: do not pace at their frame rate
  loop: true               # files and clips: start again at the end
  open_timeout_ms: 3000
  read_timeout_ms: 2000    # a stalled camera is dropped after this
  reconnect_min_ms: 200    # reconnect backoff: doubles from min up to max
  reconnect_max_ms: 3000

detector:
  name: lattice            # lattice, camshift, flow, boundary, template
  calibration_frames: 10   # flat-ground frames learnt at start and after a size change
  rig_calibration: ""      # optional rig file for metric heights (sim:// supplies its own)
  segmented_jpeg_quality: 70
  segmented_max_width: 320 # background-subtracted view reduced to at most this width (0: full size)
  params: {}               # detector parameter overrides, e.g. {"hsv.hue_low": 170}

server:
  listen: 127.0.0.1:7400   # 0.0.0.0:7400 on the rover (then auth must be hmac)
  auth: none               # hmac | none (none only on a loopback address)
  operators: []            # [{name: alice, key: <32+ hex digits>}]
  send_buffer_cap_bytes: 1048576  # skip frames for a console with more unsent
  max_connections: 8       # simultaneous consoles, TLS handshakes included
  status_period_ms: 1000
  login_timeout_ms: 5000   # Hello + Auth within this of connecting, else closed
  config_set_rate_per_s: 10  # ConfigSet per connection, sustained (excess: Reject)
  config_set_burst: 20     # ConfigSets accepted at once before the rate applies
  auth_failures_max: 5     # failed logins from one address (IPv6: one /64) within the window ...
  auth_failure_window_ms: 60000
  auth_block_ms: 30000     # ... block it this long, doubling on each further block ...
  auth_block_max_ms: 900000  # ... up to this
  drive_max_age_ms: 200    # a Drive sent longer ago than this (agent clock) is refused as stale
  tls:
    enabled: true          # false = plaintext, only on a loopback listen address
    cert_dir: ""           # agent certificate + key; "" = $STATE_DIRECTORY or ~/.local/state/activelight
    handshake_timeout_ms: 5000

merlin:
  device: ""               # e.g. /dev/ttyS0; empty = no rover (link down, drive zero)
  baud: 115200
  send_rate_hz: 20         # drive/heartbeat packets to the C167
  telemetry_timeout_ms: 500  # link down when the C167 is silent this long
  reconnect_ms: 500

safety:
  deadman_ms: 300          # zero drive when the console's commands stop
  stall_stop_ms: 150       # a gap this long in the agent's own loop stops until a fresh command
  camera_timeout_ms: 500   # zero drive when frames stop
  max_speed_mps: 2.78      # 10 km/h
  max_reverse_mps: 1.0
  max_steering_rad: 0.5
  require_detector: true   # forward motion needs a calibrated detector
  ultrasonic_stop_m: 0.3   # an echo nearer than this blocks that direction (0 = off)

recorder:
  dir: recordings          # clips are written below this folder
