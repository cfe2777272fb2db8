# Run v9953 (bench/lattice/render_variants.py, seed 9953; not in /work/var-dev): clear mud_rock under neon, 8 km/h, vibration 1.41, laser 0.96 m, camera 1.35 m, 4 mW, noise 1.78.
name: "none_mud_rock_neon_8kmh_v9953"
surface: mud_rock
lighting: neon
seed: 9953
duration_s: auto
calibration_frames: 10
vibration: 1.41
distractors: 0
tables: []
camera:
  resolution: 320x240
  fps: 5
  compression: 50
  colour_level: 100
  noise: 1.78
  auto_gain: true
  motion_blur: true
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
  laser_height_m: 0.96
  pattern_near_m: 1.92
  pattern_far_m: 3.14
  pattern_width_m: 0.94
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.35
  camera_pitch_deg: auto
  camera_yaw_deg: 2.6
  camera_roll_deg: -1.1
  hfov_deg: auto
  k1: -0.037
  k2: 0
  laser_power_mw: 4
  range_m: 10
