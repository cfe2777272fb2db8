# activelight_vision: laser segmentation, the thesis' four detectors, the
# lattice detector and MeanShift vibration compensation. Depends on OpenCV
# (plus nlohmann_json and yaml-cpp, privately, for terrain profile files).
file(GLOB ACTIVELIGHT_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(activelight_vision STATIC ${ACTIVELIGHT_VISION_SOURCES})
activelight_target_defaults(activelight_vision)
target_include_directories(activelight_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_vision PUBLIC activelight_base opencv_core opencv_imgproc
  PRIVATE opencv_video nlohmann_json::nlohmann_json yaml-cpp)
