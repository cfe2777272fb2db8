# activelight_agent_core: capture, latest-frame slot, pipeline, safety
# supervisor, MERLIN link and protocol, console server, recorder, config.
# Qt Core/Network/SerialPort only (no Gui/Widgets).

# The MERLIN packet protocol alone (shared with activelight-merlin-sim).
add_library(activelight_merlin_protocol STATIC src/merlin/protocol.cpp)
activelight_target_defaults(activelight_merlin_protocol)
target_include_directories(activelight_merlin_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(activelight_agent_core STATIC
  src/config.cpp
  src/supervisor.cpp)
activelight_target_defaults(activelight_agent_core)
target_include_directories(activelight_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_agent_core
  PUBLIC activelight_base activelight_merlin_protocol activelight_proto activelight_net
         Qt6::Core Qt6::Network Qt6::SerialPort Threads::Threads
  PRIVATE yaml-cpp spdlog::spdlog)
