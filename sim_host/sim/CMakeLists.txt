# needle_sim: the LBR Med 7 simulator (rigid-body plant, breathing tracker source, scenarios,
# fault injection, candump and CSV logs) on top of sim_host/nodes; and the lbr_sim executable.
add_library(needle_sim STATIC
  rigid_body_plant.cpp
  target_tracker_source.cpp
  tracker_faults.cpp
  scenario.cpp
  fault_injecting_port.cpp
  joint_state_csv.cpp
  simulator.cpp)
target_include_directories(needle_sim PUBLIC ${PROJECT_SOURCE_DIR})
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(needle_sim PUBLIC needle_sim_nodes needle_motion needle_trace needle_hal needle_firmware
  PRIVATE nlohmann_json::nlohmann_json needle_warnings)
set(NEEDLE_DEFAULT_SCENARIO ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/default.json CACHE INTERNAL "default simulator scenario")

# The simulator process on a SocketCAN interface (host, Linux, CLI11).
if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  find_package(CLI11 CONFIG QUIET)
  if(CLI11_FOUND)
    add_executable(lbr_sim lbr_sim_main.cpp)
    target_compile_definitions(lbr_sim PRIVATE NEEDLE_DEFAULT_SCENARIO="${NEEDLE_DEFAULT_SCENARIO}")
    target_link_libraries(lbr_sim PRIVATE needle_sim needle_runner CLI11::CLI11 needle_warnings)
  endif()
endif()
