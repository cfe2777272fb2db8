# Console tests: QTest helpers inside GoogleTest, against a loopback test agent
# speaking the real protocol, on the offscreen platform.
if(NOT TARGET activelight_console_ui)
  return()
endif()
find_package(Qt6 6.4 REQUIRED COMPONENTS Test)

add_executable(activelight_console_tests
  test_main.cpp
  test_agent.h
  test_agent.cpp
  console_fixture.h
  agent_connection_test.cpp
  certificate_trust_test.cpp
  clock_offset_test.cpp
  connection_dialog_test.cpp
  frame_decoder_test.cpp
  known_agents_test.cpp
  obstacle_alert_test.cpp
  param_profile_test.cpp
  recording_panel_test.cpp
  telemetry_panel_test.cpp
  teleop_controller_test.cpp
  tuning_panel_test.cpp
  video_view_test.cpp)
activelight_target_defaults(activelight_console_tests)
set_target_properties(activelight_console_tests PROPERTIES AUTOMOC ON)
target_link_libraries(activelight_console_tests PRIVATE
  activelight_console_ui activelight_net activelight_proto Qt6::Test Qt6::Widgets GTest::gtest)
gtest_discover_tests(activelight_console_tests
  DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT 60)

# The screenshot test runs the real binaries: activelight-agent (sim:// scene)
# and activelight-console under xvfb-run. It skips when the agent is not built.
add_executable(activelight_console_screenshot_test test_main.cpp screenshot_test.cpp)
activelight_target_defaults(activelight_console_screenshot_test)
target_compile_definitions(activelight_console_screenshot_test PRIVATE
  ACTIVELIGHT_AGENT_BIN="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/activelight-agent"
  ACTIVELIGHT_CONSOLE_BIN="$<TARGET_FILE:activelight-console>"
  ACTIVELIGHT_SCREENSHOT_OUT="${CMAKE_CURRENT_BINARY_DIR}/console-screenshot.png"
  ACTIVELIGHT_DOC_IMAGE="${PROJECT_SOURCE_DIR}/docs/images/console.png")
target_link_libraries(activelight_console_screenshot_test PRIVATE Qt6::Widgets GTest::gtest)
# Only the console is a build dependency: a full build makes the agent too,
# and building just the console's targets must not wait for the agent.
add_dependencies(activelight_console_screenshot_test activelight-console)
gtest_discover_tests(activelight_console_screenshot_test
  DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT 120)
