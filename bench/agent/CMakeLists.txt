# Agent benchmark: a console-side measuring client driven by run_agent_bench.sh.
add_executable(activelight-agent-bench-client agent_bench_client.cpp)
activelight_target_defaults(activelight-agent-bench-client)
target_link_libraries(activelight-agent-bench-client PRIVATE activelight_net activelight_proto CLI11::CLI11)
