# The fuzz harnesses and what each links. Shared by the libFuzzer build
# (fuzz/CMakeLists.txt) and the g++ replay tests (tests/fuzz/CMakeLists.txt),
# so both compile exactly the same harness code.
set(ACTIVELIGHT_FUZZ_DIR ${CMAKE_CURRENT_LIST_DIR})
set(ACTIVELIGHT_FUZZ_HARNESSES framing merlin agent_config scenario clip_meta clip_labels profile)

# Adds harness `name`'s source and libraries to `target`.
function(activelight_fuzz_harness target name)
  target_sources(${target} PRIVATE ${ACTIVELIGHT_FUZZ_DIR}/${name}_fuzzer.cpp)
  target_include_directories(${target} PRIVATE ${ACTIVELIGHT_FUZZ_DIR})
  if(name STREQUAL "framing")
    target_link_libraries(${target} PRIVATE activelight_net protobuf::libprotobuf)
  elseif(name STREQUAL "merlin")
    target_link_libraries(${target} PRIVATE activelight_merlin_protocol)
  elseif(name STREQUAL "agent_config")
    # The config loader and the safety parameters it validates, without the
    # rest of the agent (Qt, FFmpeg, vision): both are plain C++ on yaml-cpp.
    target_sources(${target} PRIVATE
      ${PROJECT_SOURCE_DIR}/agent/core/src/config.cpp
      ${PROJECT_SOURCE_DIR}/agent/core/src/supervisor.cpp)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/agent/core/include)
    target_link_libraries(${target} PRIVATE activelight_base yaml-cpp)
  elseif(name STREQUAL "scenario")
    # The scenario parser alone: the rest of activelight_sim (renderer, and
    # through it the vision library and OpenCV) is not involved in parsing.
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/common/sim/src/scenario.cpp)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/common/sim/include)
    target_compile_definitions(${target} PRIVATE
      ACTIVELIGHT_SIM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/resources/scenarios")
    target_link_libraries(${target} PRIVATE activelight_base yaml-cpp nlohmann_json::nlohmann_json)
  elseif(name STREQUAL "clip_meta" OR name STREQUAL "clip_labels")
    target_link_libraries(${target} PRIVATE activelight_media nlohmann_json::nlohmann_json)
  elseif(name STREQUAL "profile")
    # The profile parser validates every section against the named detector's
    # descriptors, so it needs the whole vision library (and OpenCV).
    target_link_libraries(${target} PRIVATE activelight_vision)
  else()
    message(FATAL_ERROR "unknown fuzz harness '${name}'")
  endif()
endfunction()
