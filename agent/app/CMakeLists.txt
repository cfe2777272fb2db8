# activelight-agent: the headless rover agent executable.
add_executable(activelight-agent main.cpp)
activelight_target_defaults(activelight-agent)
target_link_libraries(activelight-agent PRIVATE activelight_agent_core CLI11::CLI11 spdlog::spdlog)
