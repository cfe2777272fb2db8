# Daylight development run v8595 (bench/lattice/render_variants.py scenario(), seed 8595): a cylinder on grass in daylight, 5 km/h, laser 0.96 m, camera 1.49 m, 5 mW.
name: "cylinder_grass_daylight"
surface: grass
lighting: daylight
seed: 8595
duration_s: auto
calibration_frames: 10
vibration: 0.5
distractors: 2
tables: []
camera:
  resolution: 320x240
  fps: 5
  compression: 30
  colour_level: 100
  noise: 1.18
  auto_gain: true
  motion_blur: false
rover:
  speed_kmh: 5
  steering_deg: 0
obstacle:
  type: cylinder
  placement: front
  distance_m: auto
  lateral_m: auto
  size_m: auto
  colour: auto
  yaw_deg: 0
rig:
  laser_x_m: 0
  laser_height_m: 0.96
  pattern_near_m: 2.14
  pattern_far_m: 3.22
  pattern_width_m: 0.91
  rows: 20
  cols: 20
  camera_x_m: 0
  camera_y_m: 0
  camera_height_m: 1.49
  camera_pitch_deg: auto
  camera_yaw_deg: -2.9
  camera_roll_deg: -1.3
  hfov_deg: auto
  k1: -0.005
  k2: 0
  laser_power_mw: 5
  range_m: 10
