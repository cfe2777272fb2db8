# activelight_sim: the physically based laser-scene renderer (world, rig,
# camera), scenario files, contact sheets and the live simulated camera.
# Depends on OpenCV and yaml-cpp (and the vision library's RigCalibration).
file(GLOB ACTIVELIGHT_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(activelight_sim STATIC ${ACTIVELIGHT_SIM_SOURCES})
activelight_target_defaults(activelight_sim)
target_include_directories(activelight_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_sim PUBLIC activelight_base activelight_vision opencv_core
  PRIVATE activelight_media opencv_imgproc yaml-cpp)
# Fallback location of the shipped scenarios (resources/scenarios in the source tree).
target_compile_definitions(activelight_sim PRIVATE
  ACTIVELIGHT_SIM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/resources/scenarios")
