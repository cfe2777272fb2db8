# Unit tests of the agent's parts (protocol, supervisor, config, slots, ...).
add_executable(agent_tests
  merlin_protocol_test.cpp
  supervisor_test.cpp
  config_test.cpp
  latest_slot_test.cpp
  capture_test.cpp)
activelight_target_defaults(agent_tests)
target_link_libraries(agent_tests PRIVATE activelight_agent_core GTest::gtest_main)
target_compile_definitions(agent_tests PRIVATE ACTIVELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(agent_tests DISCOVERY_TIMEOUT 60)
