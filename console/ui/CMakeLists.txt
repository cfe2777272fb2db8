# activelight_console_ui: the console's widgets and its protocol client
# (connection, decoding, teleop, tuning, telemetry, recording). Links no vision code.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets Network Multimedia)
find_package(SDL2 REQUIRED)

set(console_headers
  include/activelight/console/agent_connection.h
  include/activelight/console/clock_offset.h
  include/activelight/console/connection_dialog.h
  include/activelight/console/frame_decoder.h
  include/activelight/console/gamepad_input.h
  include/activelight/console/known_agents.h
  include/activelight/console/main_window.h
  include/activelight/console/obstacle_alert.h
  include/activelight/console/param_profile.h
  include/activelight/console/plot_widget.h
  include/activelight/console/recording_panel.h
  include/activelight/console/stop_reasons.h
  include/activelight/console/telemetry_panel.h
  include/activelight/console/teleop_controller.h
  include/activelight/console/teleop_panel.h
  include/activelight/console/tuning_panel.h
  include/activelight/console/video_view.h)

add_library(activelight_console_ui STATIC
  ${console_headers}
  src/agent_connection.cpp
  src/clock_offset.cpp
  src/connection_dialog.cpp
  src/frame_decoder.cpp
  src/gamepad_input.cpp
  src/known_agents.cpp
  src/main_window.cpp
  src/obstacle_alert.cpp
  src/param_profile.cpp
  src/plot_widget.cpp
  src/recording_panel.cpp
  src/stop_reasons.cpp
  src/telemetry_panel.cpp
  src/teleop_controller.cpp
  src/teleop_panel.cpp
  src/tuning_panel.cpp
  src/video_view.cpp)
activelight_target_defaults(activelight_console_ui)
set_target_properties(activelight_console_ui PROPERTIES AUTOMOC ON)
target_include_directories(activelight_console_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(activelight_console_ui PRIVATE
  ACTIVELIGHT_CONSOLE_VERSION="${PROJECT_VERSION}")
target_link_libraries(activelight_console_ui
  PUBLIC activelight_base activelight_proto Qt6::Core Qt6::Gui Qt6::Widgets Qt6::Network
  PRIVATE activelight_net Qt6::Multimedia SDL2::SDL2)

# The alarm sound, compiled into the binary (qrc:/activelight/sounds/...).
qt_add_resources(activelight_console_ui console_sounds
  PREFIX /activelight/sounds
  BASE ${PROJECT_SOURCE_DIR}/resources/sounds
  FILES ${PROJECT_SOURCE_DIR}/resources/sounds/obstacle_alarm.wav)
