name: standstill
rover: {speed_kmh: 0}
duration_s: 4
obstacle: {type: wall, placement: center}
