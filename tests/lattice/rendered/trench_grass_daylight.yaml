# Development run v2052 (bench/lattice/render_variants.py, seed 2052): a trench on grass in daylight, 4 km/h, laser 1.04 m, camera 1.52 m, 3.6 mW.
name: "trench_grass_daylight"
surface: grass
lighting: daylight
seed: 2052
duration_s: auto
calibration_frames: 10
vibration: 1.22
distractors: 0
tables: []
camera:
  resolution: 320x240
  fps: 5
  compression: 10
  colour_level: 100
  noise: 1.23
  auto_gain: true
  motion_blur: false
rover:
  speed_kmh: 4
  steering_deg: 0
obstacle:
  type: trench
  placement: front
  distance_m: auto
  lateral_m: auto
  size_m: auto
  colour: auto
  yaw_deg: 0
rig:
  laser_x_m: 0
  laser_height_m: 1.04
  pattern_near_m: 1.83
  pattern_far_m: 2.86
  pattern_width_m: 1.23
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.52
  camera_pitch_deg: auto
  camera_yaw_deg: 0.6
  camera_roll_deg: -2.2
  hfov_deg: auto
  k1: 0.068
  k2: 0
  laser_power_mw: 3.6
  range_m: 10
