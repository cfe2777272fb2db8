# Per-target defaults: C++20 and the project's warning set (no global flags).

# Sources compiled on their own when CMAKE_UNITY_BUILD is on (the sanitizer
# presets): they define an internal helper under the same name as another
# source of their target (or in a header it includes), which a unity batch
# cannot hold. Paths relative to the project's root.
set(ACTIVELIGHT_UNITY_BUILD_EXCLUDED
  console/ui/src/main_window.cpp  # nowUs() -> int64_t; agent_connection.cpp's returns uint64_t
  tests/integration/agent_camera_test.cpp  # kSlackUs and kConfig, also in agent_safety_test.cpp
  tests/integration/agent_obstacle_test.cpp  # kSlackUs, also in agent_safety_test.cpp
  tests/integration/agent_fault_tls_test.cpp  # kAuthYaml, also in agent_fault_network_test.cpp
)

# Sources on which GCC 12 raises a false -Wmaybe-uninitialized inside
# libstdc++'s <regex> (std::function in the regex automaton) when compiled
# with -fsanitize at -O1; GCC's manual notes that sanitizers raise the rate of
# false positives of exactly that warning. Only in sanitizer builds: every
# other build keeps the warning (and -Werror) for them.
set(ACTIVELIGHT_SANITIZER_NO_MAYBE_UNINITIALIZED
  tests/integration/process_fixture.cpp
)

function(activelight_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(ACTIVELIGHT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  set(gcc_sanitizer_build OFF)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_FLAGS MATCHES "-fsanitize=")
    set(gcc_sanitizer_build ON)
  endif()
  if(CMAKE_UNITY_BUILD OR gcc_sanitizer_build)
    get_target_property(sources ${target} SOURCES)
    get_target_property(source_dir ${target} SOURCE_DIR)
    foreach(source IN LISTS sources)
      cmake_path(ABSOLUTE_PATH source BASE_DIRECTORY ${source_dir} OUTPUT_VARIABLE path)
      cmake_path(RELATIVE_PATH path BASE_DIRECTORY ${PROJECT_SOURCE_DIR})
      if(CMAKE_UNITY_BUILD AND path IN_LIST ACTIVELIGHT_UNITY_BUILD_EXCLUDED)
        set_source_files_properties(${source} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
      endif()
      # A source with its own compile options is also left out of unity batches.
      if(gcc_sanitizer_build AND path IN_LIST ACTIVELIGHT_SANITIZER_NO_MAYBE_UNINITIALIZED)
        set_source_files_properties(${source} PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
      endif()
    endforeach()
  endif()
endfunction()
