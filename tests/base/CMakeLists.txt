# Tests of the vocabulary types in common/base.
add_executable(base_tests status_test.cpp utf8_test.cpp)
activelight_target_defaults(base_tests)
target_link_libraries(base_tests PRIVATE activelight_base GTest::gtest_main)
gtest_discover_tests(base_tests DISCOVERY_TIMEOUT 60)
