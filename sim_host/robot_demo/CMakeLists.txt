# robot_demo: a first look at the robot model (README's first command until the main job lands).
add_executable(robot_demo robot_demo_main.cpp)
target_link_libraries(robot_demo PRIVATE needle_firmware needle_warnings)
