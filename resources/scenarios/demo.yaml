# System demo: the rover drives over a road at dusk towards a box.
name: demo
surface: road
lighting: dusk
seed: 1
calibration_frames: 10
camera:
  resolution: 320x240
  fps: 10
  compression: 30
  colour_level: 100
rover:
  speed_kmh: 3
obstacle:
  type: box
  placement: front
  distance_m: 6
