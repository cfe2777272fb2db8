# Tests for activelight_evaluation (scoring, report, frames CSV) and for the
# activelight-eval binary on clips written with ClipWriter and rendered by
# activelight-sim.
add_executable(activelight_evaluation_tests
  scoring_test.cpp
  frames_csv_test.cpp
  report_test.cpp)
activelight_target_defaults(activelight_evaluation_tests)
target_link_libraries(activelight_evaluation_tests PRIVATE activelight_evaluation nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(activelight_evaluation_tests DISCOVERY_TIMEOUT 60)

# The real binary, started as a user would (needs the detectors to link).
add_executable(activelight_eval_cli_tests eval_cli_test.cpp)
activelight_target_defaults(activelight_eval_cli_tests)
add_dependencies(activelight_eval_cli_tests activelight-eval activelight-sim)
target_compile_definitions(activelight_eval_cli_tests PRIVATE
  ACTIVELIGHT_EVAL_BINARY="$<TARGET_FILE:activelight-eval>"
  ACTIVELIGHT_SIM_BINARY="$<TARGET_FILE:activelight-sim>"
  ACTIVELIGHT_BOX_SCENARIO="${PROJECT_SOURCE_DIR}/resources/scenarios/box_indoor_dark.yaml")
target_link_libraries(activelight_eval_cli_tests PRIVATE activelight_media opencv_imgproc
  nlohmann_json::nlohmann_json GTest::gtest_main)
gtest_discover_tests(activelight_eval_cli_tests DISCOVERY_TIMEOUT 60)
