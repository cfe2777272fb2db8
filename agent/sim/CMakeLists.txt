# activelight-sim: the simulator's command line (render, matrix, preview, rig).
# activelight_sim_tools holds the clip writing so tests can call it directly.
add_library(activelight_sim_tools STATIC clip_render.cpp)
activelight_target_defaults(activelight_sim_tools)
target_include_directories(activelight_sim_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(activelight_sim_tools PUBLIC activelight_sim activelight_base
  PRIVATE activelight_media activelight_vision opencv_imgcodecs Threads::Threads)

add_executable(activelight-sim main.cpp)
activelight_target_defaults(activelight-sim)
target_link_libraries(activelight-sim PRIVATE activelight_sim_tools activelight_sim activelight_vision
  opencv_imgcodecs CLI11::CLI11)
install(TARGETS activelight-sim RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/scenarios/ DESTINATION share/activelight/scenarios)
