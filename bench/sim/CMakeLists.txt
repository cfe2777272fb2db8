# Simulator speed benchmark (render frames/s, JPEG encode separately).
add_executable(activelight_sim_bench sim_bench.cpp)
activelight_target_defaults(activelight_sim_bench)
target_link_libraries(activelight_sim_bench PRIVATE activelight_sim opencv_core opencv_imgcodecs
  benchmark::benchmark)
