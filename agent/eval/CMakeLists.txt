# activelight-eval: replays clips through the detectors and prints the thesis'
# Chapter 5 tables (docs/eval.md).
add_executable(activelight-eval
  src/clip_runner.cpp
  src/detector_setup.cpp
  src/main.cpp)
activelight_target_defaults(activelight-eval)
target_include_directories(activelight-eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight-eval PRIVATE activelight_evaluation activelight_media activelight_vision
  CLI11::CLI11 nlohmann_json::nlohmann_json opencv_core Threads::Threads)
