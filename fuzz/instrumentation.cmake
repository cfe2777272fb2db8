# Instruments the whole build for the libFuzzer harnesses (ACTIVELIGHT_BUILD_FUZZERS).
# Included by the top-level CMakeLists.txt before any target is defined, because the
# libraries the harnesses link need coverage and sanitizer instrumentation as well.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR
    "ACTIVELIGHT_BUILD_FUZZERS needs clang (libFuzzer); configure with CXX=clang++ "
    "(compiler is ${CMAKE_CXX_COMPILER_ID})")
endif()
set(ACTIVELIGHT_FUZZ_SANITIZERS "address,undefined" CACHE STRING
  "Sanitizers compiled into the fuzz build (-fsanitize list besides fuzzer)")
# -fno-sanitize-recover: a UBSan finding aborts the run so libFuzzer records it as a crash.
add_compile_options(
  -fsanitize=fuzzer-no-link,${ACTIVELIGHT_FUZZ_SANITIZERS}
  -fno-sanitize-recover=all
  -fno-omit-frame-pointer
  -g)
add_link_options(-fsanitize=${ACTIVELIGHT_FUZZ_SANITIZERS})
