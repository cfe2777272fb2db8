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
