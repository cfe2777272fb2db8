# Thesis Table 5/6 conditions: box ahead on an indoor floor, lights off.
name: box_indoor_dark
surface: indoor
lighting: dark
seed: 1
camera: {resolution: 320x240, fps: 5, compression: 30, colour_level: 100}
rover: {speed_kmh: 5}
obstacle: {type: box, placement: front}
