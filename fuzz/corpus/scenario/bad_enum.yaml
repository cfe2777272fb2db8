surface: lava
