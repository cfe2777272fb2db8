# activelight_agent_core: capture, latest-frame slot, pipeline, safety
# supervisor, MERLIN link and protocol, console server, recorder, config.
# Qt Core/Network/SerialPort only (no Gui/Widgets).

# The MERLIN packet protocol alone (shared with activelight-merlin-sim).
add_library(activelight_merlin_protocol STATIC src/merlin/protocol.cpp)
activelight_target_defaults(activelight_merlin_protocol)
target_include_directories(activelight_merlin_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The console server's TLS certificate is generated with libcrypto.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

set(AGENT_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include/activelight/agent)
add_library(activelight_agent_core STATIC
  ${AGENT_INCLUDE}/agent.h
  ${AGENT_INCLUDE}/auth_limiter.h
  ${AGENT_INCLUDE}/console_server.h
  ${AGENT_INCLUDE}/tls_identity.h
  ${AGENT_INCLUDE}/merlin/link.h
  src/agent.cpp
  src/agent_requests.cpp
  src/auth_limiter.cpp
  src/capture.cpp
  src/capture_sources.cpp
  src/config.cpp
  src/console_server.cpp
  src/detection_proto.cpp
  src/merlin/link.cpp
  src/pipeline.cpp
  src/recorder.cpp
  src/supervisor.cpp
  src/tls_identity.cpp)
activelight_target_defaults(activelight_agent_core)
set_target_properties(activelight_agent_core PROPERTIES AUTOMOC ON)
target_include_directories(activelight_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_agent_core
  PUBLIC activelight_base activelight_merlin_protocol activelight_proto activelight_net
         activelight_media activelight_vision
         Qt6::Core Qt6::Network Qt6::SerialPort Threads::Threads opencv_core
  PRIVATE opencv_imgproc yaml-cpp spdlog::spdlog PkgConfig::FFMPEG nlohmann_json::nlohmann_json OpenSSL::Crypto)
# The live simulator is optional: without it sim:// sources report an error.
if(TARGET activelight_sim)
  target_link_libraries(activelight_agent_core PRIVATE activelight_sim)
  target_compile_definitions(activelight_agent_core PRIVATE ACTIVELIGHT_AGENT_HAVE_SIM=1)
endif()
