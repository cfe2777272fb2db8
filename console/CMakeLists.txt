# The Qt Widgets operator console (one target per subfolder).
add_subdirectory(ui)    # activelight_console_ui: windows, views, teleop, tuning, plots, connection
add_subdirectory(app)   # activelight-console
