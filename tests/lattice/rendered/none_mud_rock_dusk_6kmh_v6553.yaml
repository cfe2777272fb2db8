# Run v6553 (bench/lattice/render_variants.py, seed 6553; the rough-ground set of docs/lattice.md, not in /work/var-dev): clear mud_rock at dusk, 6 km/h, vibration 0.98, laser 1.05 m at 3.1 mW, camera 1.62 m.
name: "none_mud_rock_dusk_6kmh_v6553"
surface: mud_rock
lighting: dusk
seed: 6553
vibration: 0.98
distractors: 2
camera: {resolution: 320x240, fps: 5, compression: 50, colour_level: 100, noise: 1.21, motion_blur: false}
rover: {speed_kmh: 6}
rig: {laser_height_m: 1.05, camera_height_m: 1.62, pattern_near_m: 2.09, pattern_far_m: 3.38, pattern_width_m: 0.81, camera_yaw_deg: 0.6, camera_roll_deg: -1.6, k1: -0.037, laser_power_mw: 3.1}
obstacle: {type: none}
