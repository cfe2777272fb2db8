# Simulator tests: geometry against closed form, photometry, determinism,
# clip validity (real ffprobe), scenario validation, live simulation.
add_executable(activelight_sim_tests
  rig_test.cpp scene_test.cpp renderer_test.cpp scenario_test.cpp clip_render_test.cpp
  live_simulation_test.cpp matrix_test.cpp)
activelight_target_defaults(activelight_sim_tests)
target_link_libraries(activelight_sim_tests PRIVATE activelight_sim activelight_sim_tools activelight_media
  activelight_vision opencv_core opencv_imgproc opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(activelight_sim_tests PRIVATE
  ACTIVELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(activelight_sim_tests DISCOVERY_TIMEOUT 60)
