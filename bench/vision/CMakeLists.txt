# activelight_vision_bench: per-frame speed of segmentation, MeanShift and the
# thesis' four detectors (Google Benchmark; one core; decode excluded).
add_executable(activelight_vision_bench vision_bench.cpp)
activelight_target_defaults(activelight_vision_bench)
# templateMatchBench times the template detector's internal correlation.
target_include_directories(activelight_vision_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision
  ${PROJECT_SOURCE_DIR}/common/vision/src)
target_link_libraries(activelight_vision_bench PRIVATE activelight_vision opencv_imgproc
  benchmark::benchmark)
