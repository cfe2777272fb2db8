# Run v6528 (bench/lattice/render_variants.py, seed 6528; not in /work/var-dev): clear mud_rock in the dark, 10 km/h, vibration 1.41, laser 1.0 m, camera 1.57 m, k1 -0.11.
name: "none_mud_rock_dark_10kmh_v6528"
surface: mud_rock
lighting: dark
seed: 6528
duration_s: auto
calibration_frames: 10
vibration: 1.41
distractors: 0
tables: []
camera:
  resolution: 320x240
  fps: 5
  compression: 30
  colour_level: 100
  noise: 0.61
  auto_gain: true
  motion_blur: true
rover:
  speed_kmh: 10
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
  laser_height_m: 1
  pattern_near_m: 2.08
  pattern_far_m: 3.14
  pattern_width_m: 0.83
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.57
  camera_pitch_deg: auto
  camera_yaw_deg: 1.2
  camera_roll_deg: 2.4
  hfov_deg: auto
  k1: -0.11
  k2: 0
  laser_power_mw: 8.9
  range_m: 10
