# libFuzzer harnesses for every parser that reads untrusted input (see
# docs/fuzzing.md). Built only with ACTIVELIGHT_BUILD_FUZZERS=ON and clang; the
# whole build is then instrumented by fuzz/instrumentation.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/harnesses.cmake)

foreach(harness IN LISTS ACTIVELIGHT_FUZZ_HARNESSES)
  set(target activelight_fuzz_${harness})
  add_executable(${target})
  activelight_target_defaults(${target})
  activelight_fuzz_harness(${target} ${harness})
  # libFuzzer's main() and its coverage-guided driver.
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${target} PROPERTIES OUTPUT_NAME activelight-fuzz-${harness})
  list(APPEND ACTIVELIGHT_FUZZ_TARGETS ${target})
endforeach()
add_custom_target(activelight_fuzzers DEPENDS ${ACTIVELIGHT_FUZZ_TARGETS})
