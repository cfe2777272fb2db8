# Fuzz smoke: every harness in fuzz/ compiled with the normal compiler and
# driven by GoogleTest over its seed corpus and deterministic mutations
# (libFuzzer itself runs only in the clang build, see docs/fuzzing.md).
include(${PROJECT_SOURCE_DIR}/fuzz/harnesses.cmake)

foreach(harness IN LISTS ACTIVELIGHT_FUZZ_HARNESSES)
  set(target fuzz_${harness}_replay_tests)
  add_executable(${target} fuzz_replay_test.cpp)
  activelight_target_defaults(${target})
  activelight_fuzz_harness(${target} ${harness})
  target_compile_definitions(${target} PRIVATE
    ACTIVELIGHT_FUZZ_CORPUS="${PROJECT_SOURCE_DIR}/fuzz/corpus/${harness}")
  target_link_libraries(${target} PRIVATE GTest::gtest_main)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${harness}/")
endforeach()
