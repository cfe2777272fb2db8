# activelight_vision: laser segmentation, the thesis' four detectors, the
# lattice detector and MeanShift vibration compensation. Depends on OpenCV
# (plus nlohmann_json and yaml-cpp, privately, for terrain profile files).
file(GLOB ACTIVELIGHT_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The lattice detector's AVX2 kernels, chosen at run time where the CPU has
# AVX2 (src/lattice_simd.h): x86-64 with GCC or Clang only. -mavx2 alone (no
# -mfma) and no contraction, so they give the baseline kernels' bits.
set(ACTIVELIGHT_VISION_AVX2_SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/lattice_simd_avx2.cpp)
set(ACTIVELIGHT_VISION_AVX2 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(ACTIVELIGHT_VISION_AVX2 ON)
  set_source_files_properties(${ACTIVELIGHT_VISION_AVX2_SOURCE} PROPERTIES
    COMPILE_OPTIONS "-mavx2;-ffp-contract=off" SKIP_UNITY_BUILD_INCLUSION ON)
else()
  list(REMOVE_ITEM ACTIVELIGHT_VISION_SOURCES ${ACTIVELIGHT_VISION_AVX2_SOURCE})
endif()
add_library(activelight_vision STATIC ${ACTIVELIGHT_VISION_SOURCES})
activelight_target_defaults(activelight_vision)
if(ACTIVELIGHT_VISION_AVX2)
  target_compile_definitions(activelight_vision PRIVATE ACTIVELIGHT_LATTICE_AVX2=1)
endif()
target_include_directories(activelight_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_vision PUBLIC activelight_base opencv_core opencv_imgproc
  PRIVATE opencv_video nlohmann_json::nlohmann_json yaml-cpp)
