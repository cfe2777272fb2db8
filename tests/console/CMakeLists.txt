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
  clock_offset_test.cpp
  frame_decoder_test.cpp
  obstacle_alert_test.cpp
  param_profile_test.cpp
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
