# Tests for activelight_net: framing decoder, Envelope parsing, HMAC auth.
add_executable(activelight_net_tests
  frame_decoder_test.cpp
  envelope_test.cpp
  auth_test.cpp)
activelight_target_defaults(activelight_net_tests)
target_link_libraries(activelight_net_tests PRIVATE activelight_net GTest::gtest_main)
gtest_discover_tests(activelight_net_tests DISCOVERY_TIMEOUT 60)
