# Speed of the lattice detector against a plain OpenCV CamShift pipeline on
# the same frames (one core, JPEG decode excluded), and of its vibration
# estimators. Frames come from the lattice tests' ray-cast scene renderer, and
# with LATTICE_BENCH_CLIP=DIR also from a recorded clip.
add_executable(lattice_bench lattice_bench.cpp ${PROJECT_SOURCE_DIR}/tests/lattice/synthetic_scene.cpp)
activelight_target_defaults(lattice_bench)
target_include_directories(lattice_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/lattice)
target_link_libraries(lattice_bench PRIVATE activelight_vision activelight_media opencv_imgproc opencv_imgcodecs
  opencv_video benchmark::benchmark)

# Diagnostic replay of a clip through the lattice detector (per-frame dot
# counts, hazard dots, annotated frames; with LATTICE_PROBE_TRUTH=1 the found
# dots against the simulator's beams); not a benchmark, a development tool.
add_executable(lattice_probe lattice_probe.cpp)
activelight_target_defaults(lattice_probe)
target_include_directories(lattice_probe PRIVATE ${PROJECT_SOURCE_DIR}/common/vision/src)
target_link_libraries(lattice_probe PRIVATE activelight_vision activelight_media activelight_sim opencv_imgcodecs
  opencv_imgproc)
