# Simulator matrix run none_mud_rock-neon_4kmh_c30_col100_5fps_320x240_s1 (activelight-sim matrix --seeds 1).
name: "none_mud_rock_neon_4kmh"
surface: mud_rock
lighting: neon
seed: 1
duration_s: auto
calibration_frames: 10
vibration: 1
distractors: 0
tables: ["clear"]
camera:
  resolution: 320x240
  fps: 5
  compression: 30
  colour_level: 100
  noise: 1
  auto_gain: true
  motion_blur: false
rover:
  speed_kmh: 4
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
  pattern_near_m: 2
  pattern_far_m: 3
  pattern_width_m: 1
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.4
  camera_pitch_deg: auto
  camera_yaw_deg: 0
  camera_roll_deg: 0
  hfov_deg: auto
  k1: 0
  k2: 0
  laser_power_mw: 5
  range_m: 10
