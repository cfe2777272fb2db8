# Tests of the lattice detector: spot centroids, lattice indexing, hazard
# rules and detection on ray-cast synthetic scenes (and rendered clips when
# the simulator library is available).
add_executable(lattice_tests
  synthetic_scene.cpp
  lattice_spots_test.cpp
  lattice_index_test.cpp
  lattice_hazard_test.cpp
  lattice_detector_test.cpp
  lattice_motion_test.cpp
  lattice_score_plane_test.cpp
  lattice_alias_test.cpp
  lattice_calibration_test.cpp
  lattice_calibration_mode_test.cpp
  lattice_block_test.cpp
  lattice_references_test.cpp
  lattice_simd_test.cpp
  lattice_deformation_test.cpp
  lattice_vote_test.cpp
  lattice_distance_test.cpp
  lattice_coarse_test.cpp
  lattice_assign_test.cpp
  lattice_peak_fit_test.cpp
  lattice_path_sample_test.cpp)
activelight_target_defaults(lattice_tests)
# The score plane, reference, SIMD, assignment, peak-fit and path-sample tests read the detector's internal headers.
target_include_directories(lattice_tests PRIVATE ${PROJECT_SOURCE_DIR}/common/vision/src)
target_link_libraries(lattice_tests PRIVATE activelight_vision opencv_imgcodecs opencv_imgproc GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(lattice_tests DISCOVERY_TIMEOUT 60)

# Rendered scenes under weak laser light, when the simulator is built.
if(TARGET activelight_sim)
  add_executable(lattice_rendered_tests rendered/lattice_rendered_test.cpp)
  activelight_target_defaults(lattice_rendered_tests)
  target_compile_definitions(lattice_rendered_tests PRIVATE
    ACTIVELIGHT_LATTICE_SCENARIOS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/rendered")
  # The rendered-scene run is the one the thesis detectors' rendered tests use.
  target_include_directories(lattice_rendered_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision)
  target_link_libraries(lattice_rendered_tests PRIVATE activelight_sim activelight_vision opencv_imgcodecs
    GTest::gtest_main)
  gtest_discover_tests(lattice_rendered_tests DISCOVERY_TIMEOUT 60)
endif()
