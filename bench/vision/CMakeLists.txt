# activelight_vision_bench: per-frame speed of segmentation, MeanShift and the
# thesis' four detectors (Google Benchmark; one core; decode excluded), on
# synthetic scenes and on simulator-rendered runs of the thesis matrix.
add_executable(activelight_vision_bench vision_bench.cpp)
activelight_target_defaults(activelight_vision_bench)
# templateMatchBench times the template detector's internal correlation.
target_include_directories(activelight_vision_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/vision
  ${PROJECT_SOURCE_DIR}/common/vision/src)
target_link_libraries(activelight_vision_bench PRIVATE activelight_sim activelight_vision
  opencv_imgproc opencv_imgcodecs benchmark::benchmark)
