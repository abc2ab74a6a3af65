# sim_host: the simulator and host runner (motion: synthetic breathing; nodes: the simulated
# CAN drive and tracker nodes under the simulator).
add_subdirectory(motion)
add_subdirectory(sim)
add_subdirectory(runner)
add_subdirectory(display)
add_subdirectory(nodes)
add_subdirectory(robot_demo)
