# Integration tests that start the real binaries (agent, merlin-sim) with
# socat ptys and ffmpeg's HTTP server; everything on 127.0.0.1.
add_executable(agent_integration_tests
  process_fixture.cpp
  tls_client.cpp
  agent_safety_test.cpp
  agent_camera_test.cpp
  agent_protocol_test.cpp
  agent_obstacle_test.cpp
  agent_tls_test.cpp)
activelight_target_defaults(agent_integration_tests)
find_package(OpenSSL REQUIRED COMPONENTS SSL Crypto)
target_link_libraries(agent_integration_tests PRIVATE activelight_net activelight_proto activelight_media
  OpenSSL::SSL OpenSSL::Crypto GTest::gtest_main)
target_compile_definitions(agent_integration_tests PRIVATE
  ACTIVELIGHT_AGENT_BIN="$<TARGET_FILE:activelight-agent>"
  ACTIVELIGHT_MERLIN_SIM_BIN="$<TARGET_FILE:activelight-merlin-sim>"
  ACTIVELIGHT_SIM_BIN="$<TARGET_FILE:activelight-sim>"
  ACTIVELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(agent_integration_tests activelight-agent activelight-merlin-sim activelight-sim)
gtest_discover_tests(agent_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS integration RUN_SERIAL TRUE)

# Fault-injection and soak tests (docs/agent.md, "Fault-injection tests"):
# `ctest --preset ci -R AgentFault`. activelight-test-driver is the separate
# console process they kill.
add_executable(activelight-test-driver test_driver.cpp process_fixture.cpp)
activelight_target_defaults(activelight-test-driver)
target_link_libraries(activelight-test-driver PRIVATE activelight_net activelight_proto CLI11::CLI11)
add_executable(agent_fault_tests
  process_fixture.cpp
  tls_client.cpp
  fault_fixture.cpp
  fault_proxy.cpp
  agent_fault_test.cpp
  agent_fault_network_test.cpp
  agent_fault_tls_test.cpp)
activelight_target_defaults(agent_fault_tests)
find_package(OpenSSL REQUIRED COMPONENTS SSL Crypto)
target_link_libraries(agent_fault_tests PRIVATE activelight_net activelight_proto OpenSSL::SSL OpenSSL::Crypto
  GTest::gtest_main)
foreach(target IN ITEMS activelight-test-driver agent_fault_tests)
  target_compile_definitions(${target} PRIVATE
    ACTIVELIGHT_AGENT_BIN="$<TARGET_FILE:activelight-agent>"
    ACTIVELIGHT_MERLIN_SIM_BIN="$<TARGET_FILE:activelight-merlin-sim>"
    ACTIVELIGHT_SIM_BIN="$<TARGET_FILE:activelight-sim>"
    ACTIVELIGHT_TEST_DRIVER_BIN="$<TARGET_FILE:activelight-test-driver>"
    ACTIVELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_dependencies(agent_fault_tests activelight-agent activelight-merlin-sim activelight-test-driver)
gtest_discover_tests(agent_fault_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS "integration;fault" RUN_SERIAL TRUE)
