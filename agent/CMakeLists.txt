# The rover agent and the command-line tools (one target per subfolder).
add_subdirectory(core)         # activelight_agent_core: capture, pipeline, supervisor, MERLIN link, server, recorder
add_subdirectory(app)          # activelight-agent
add_subdirectory(sim)          # activelight-sim
add_subdirectory(eval)         # activelight-eval
add_subdirectory(merlin_sim)   # activelight-merlin-sim
