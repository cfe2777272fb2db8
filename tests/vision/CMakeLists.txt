# Tests of activelight_vision's segmentation, MeanShift, profiles and the
# thesis' four detectors (the lattice detector has its own folder).
file(GLOB ACTIVELIGHT_VISION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(activelight_vision_tests ${ACTIVELIGHT_VISION_TEST_SOURCES})
activelight_target_defaults(activelight_vision_tests)
target_compile_definitions(activelight_vision_tests PRIVATE
  ACTIVELIGHT_PROFILES_DIR="${PROJECT_SOURCE_DIR}/resources/profiles")
# camshift_window_test checks the detector's internal CamShift against OpenCV's,
# template_match_test the template detector's correlation against matchTemplate.
target_include_directories(activelight_vision_tests PRIVATE
  ${PROJECT_SOURCE_DIR}/common/vision/src)
target_link_libraries(activelight_vision_tests PRIVATE activelight_vision opencv_imgproc
  opencv_video GTest::gtest_main)
gtest_discover_tests(activelight_vision_tests DISCOVERY_TIMEOUT 60)

# The same detectors on scenes rendered by the simulator, when it is built.
if(TARGET activelight_sim)
  add_executable(activelight_vision_rendered_tests rendered/rendered_scene_test.cpp
    rendered/template_match_rendered_test.cpp)
  activelight_target_defaults(activelight_vision_rendered_tests)
  target_compile_definitions(activelight_vision_rendered_tests PRIVATE
    ACTIVELIGHT_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/resources/scenarios")
  # template_match_rendered_test checks the template detector's internal
  # correlation against OpenCV's.
  target_include_directories(activelight_vision_rendered_tests PRIVATE
    ${PROJECT_SOURCE_DIR}/common/vision/src ${PROJECT_SOURCE_DIR}/tests/vision)
  target_link_libraries(activelight_vision_rendered_tests PRIVATE activelight_sim
    activelight_vision opencv_imgcodecs GTest::gtest_main)
  gtest_discover_tests(activelight_vision_rendered_tests DISCOVERY_TIMEOUT 60)
endif()
