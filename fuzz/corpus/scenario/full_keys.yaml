name: tree_grass_daylight
surface: grass
lighting: daylight
seed: 7
duration_s: 12
calibration_frames: 10
vibration: 1.5
distractors: 3
tables: ["5.4", "5.5"]
camera: {resolution: 640x480, fps: 10, compression: 20, colour_level: 80, noise: 1.2, auto_gain: true, motion_blur: true}
rover: {speed_kmh: 4, steering_deg: -5}
obstacle: {type: cylinder, placement: left, distance_m: 5, lateral_m: 0.4, size_m: [0.3, 0.3, 0.6], colour: [0.4, 0.3, 0.2], yaw_deg: 15}
rig:
  laser_x_m: 0
  laser_height_m: 1
  pattern_near_m: 2
  pattern_far_m: 3
  pattern_width_m: 1
  rows: 20
  cols: 20
  camera_x_m: -0.25
  camera_y_m: 0
  camera_height_m: 1.4
  camera_pitch_deg: 30
  camera_yaw_deg: 0
  camera_roll_deg: 0
  hfov_deg: 40
  k1: -0.05
  k2: 0.01
  laser_power_mw: 5
  range_m: 10
