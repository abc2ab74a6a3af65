# Simulated CANopen nodes of the needle bus: CiA 402 drives (with a DrivePlant for the
# physics), the tracker gateway, and the host that runs them on one CAN port.
add_library(needle_sim_nodes STATIC
  canopen_node.cpp
  drive_node.cpp
  drive_plant.cpp
  node_host.cpp
  tracker_node.cpp)
target_include_directories(needle_sim_nodes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_sim_nodes PUBLIC needle_hal needle_firmware PRIVATE needle_warnings)

# The node process on a SocketCAN interface (vcan0 in the tests).
find_package(CLI11 CONFIG QUIET)
if(CLI11_FOUND AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_executable(needle_sim_nodes_main sim_nodes_main.cpp)
  set_target_properties(needle_sim_nodes_main PROPERTIES OUTPUT_NAME needle_sim_nodes)
  target_link_libraries(needle_sim_nodes_main PRIVATE needle_sim_nodes CLI11::CLI11 needle_warnings)
endif()
