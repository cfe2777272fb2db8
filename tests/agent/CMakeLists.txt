# Unit tests of the agent's parts (protocol, supervisor, config, slots,
# capture incl. an in-test Axis-style HTTP camera with Basic/Digest auth,
# recorder, the reduced segmented view).
add_executable(agent_tests
  auth_limiter_test.cpp
  merlin_protocol_test.cpp
  supervisor_test.cpp
  config_test.cpp
  latest_slot_test.cpp
  capture_test.cpp
  capture_http_test.cpp
  mjpeg_http_server.cpp
  recorder_test.cpp
  segmented_view_test.cpp
  detection_proto_test.cpp)
activelight_target_defaults(agent_tests)
target_link_libraries(agent_tests PRIVATE activelight_agent_core activelight_media opencv_imgproc
  nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(agent_tests PRIVATE ACTIVELIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(agent_tests DISCOVERY_TIMEOUT 60)

# The console server on real loopback sockets (TLS, limits) and the TLS
# identity files; a program of its own as it runs a Qt event loop.
add_executable(agent_server_tests console_server_test.cpp tls_identity_test.cpp)
activelight_target_defaults(agent_server_tests)
target_link_libraries(agent_server_tests PRIVATE activelight_agent_core Qt6::Network GTest::gtest_main)
gtest_discover_tests(agent_server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
