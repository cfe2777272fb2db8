# Run v6488 (bench/lattice/render_variants.py, seed 6488; not in /work/var-dev): clear mud_rock under neon, 8 km/h, vibration 1.98, laser 1.01 m, camera 1.43 m, k1 -0.071.
name: "none_mud_rock_neon_8kmh_v6488"
surface: mud_rock
lighting: neon
seed: 6488
duration_s: auto
calibration_frames: 10
vibration: 1.98
distractors: 0
tables: []
camera:
  resolution: 320x240
  fps: 5
  compression: 10
  colour_level: 100
  noise: 1.76
  auto_gain: true
  motion_blur: false
rover:
  speed_kmh: 8
  steering_deg: 0
obstacle:
  type: none
  placement: front
  distance_m: auto
  lateral_m: auto
  size_m: auto
  colour: auto
  yaw_deg: 0
rig:
  laser_x_m: 0
  laser_height_m: 1.01
  pattern_near_m: 1.77
  pattern_far_m: 2.93
  pattern_width_m: 1.11
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.43
  camera_pitch_deg: auto
  camera_yaw_deg: -1.5
  camera_roll_deg: -0
  hfov_deg: auto
  k1: -0.071
  k2: 0
  laser_power_mw: 8.2
  range_m: 10
