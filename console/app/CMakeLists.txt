# activelight-console: the operator console executable.
add_executable(activelight-console src/main.cpp)
activelight_target_defaults(activelight-console)
target_compile_definitions(activelight-console PRIVATE ACTIVELIGHT_CONSOLE_VERSION="${PROJECT_VERSION}")
target_link_libraries(activelight-console PRIVATE activelight_console_ui Qt6::Widgets)
