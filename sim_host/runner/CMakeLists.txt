# The host runner: the closed loop (controller <-> simulator, direct or over CAN) as a library
# (the integration tests use it) and the main job's needle_insertion command (CLI11, host only).
if(NOT TARGET needle_sim OR NOT TARGET needle_gp_fit OR NOT TARGET needle_path_file OR NOT TARGET needle_app)
  message(STATUS "sim_host/runner: needs needle_sim, needle_gp_fit, needle_path_file and needle_app; not built")
  return()
endif()
add_library(needle_runner STATIC
  direct_plant_io.cpp
  run_setup.cpp
  run_recorder.cpp
  truth_log.cpp
  closed_loop.cpp)
target_include_directories(needle_runner PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(needle_runner PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(needle_runner PUBLIC needle_sim needle_app needle_gp_fit needle_path_file needle_hal needle_firmware
  nlohmann_json::nlohmann_json PRIVATE needle_warnings)

if(NOT CMAKE_CROSSCOMPILING)
  find_package(CLI11 CONFIG QUIET)
  if(CLI11_FOUND)
    add_executable(needle_insertion needle_insertion_main.cpp)
    target_compile_definitions(needle_insertion PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_libraries(needle_insertion PRIVATE needle_runner CLI11::CLI11 needle_warnings)
  endif()
endif()

# Scorer of the two-process main job (needle_controller + lbr_sim), from their logs.
if(NOT CMAKE_CROSSCOMPILING AND CLI11_FOUND AND TARGET needle_app)
  add_executable(score_run score_run_main.cpp)
  target_link_libraries(score_run PRIVATE needle_runner needle_app CLI11::CLI11 needle_warnings)
endif()
