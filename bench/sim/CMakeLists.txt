# Simulator speed benchmark (render frames/s, JPEG encode separately).
add_executable(activelight_sim_bench sim_bench.cpp)
activelight_target_defaults(activelight_sim_bench)
target_link_libraries(activelight_sim_bench PRIVATE activelight_sim opencv_core opencv_imgcodecs
  benchmark::benchmark)

# Ground truth of the dot pattern's image position per frame of a scenario
# (nearest/farthest row, visibility, gain), to check a detector's vibration estimate.
add_executable(activelight_sim_pattern_truth sim_pattern_truth.cpp)
activelight_target_defaults(activelight_sim_pattern_truth)
target_link_libraries(activelight_sim_pattern_truth PRIVATE activelight_sim)
