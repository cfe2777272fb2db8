# activelight-merlin-sim: the C167 side of the MERLIN serial link on a pty.
add_executable(activelight-merlin-sim main.cpp rover_model.cpp)
activelight_target_defaults(activelight-merlin-sim)
target_include_directories(activelight-merlin-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(activelight-merlin-sim PRIVATE activelight_merlin_protocol CLI11::CLI11)
