# Libraries shared by the agent, the console and the tools. No GUI dependency.
add_subdirectory(base)
add_subdirectory(net)
add_subdirectory(media)
add_subdirectory(sim)
add_subdirectory(vision)
add_subdirectory(eval)
