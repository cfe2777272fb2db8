# Negative obstacle: the ground ends (cliff edge) on sand at night.
name: precipice_sand_night
surface: sand
lighting: dark
seed: 2
camera: {resolution: 320x240, fps: 5, compression: 30}
rover: {speed_kmh: 5}
obstacle: {type: precipice, placement: front}
