# Offline path planner (host tool). needle_path_planner: planning and validation (Eigen only);
# needle_path_file: intervention and path files (JSON via codegen/param_file, CRC-32);
# plan_path: the command-line tool (CLI11, not in the cross build). The libraries are also
# cross-built so the CLIK tests use real planned paths under qemu-aarch64.
add_library(needle_path_planner STATIC
  speed_profile.cpp
  inverse_kinematics.cpp
  path_planner.cpp)
target_include_directories(needle_path_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_path_planner PUBLIC needle_firmware Eigen3::Eigen PRIVATE needle_warnings)

if(TARGET needle_param_file)
  add_library(needle_path_file STATIC path_file.cpp)
  target_link_libraries(needle_path_file PUBLIC needle_path_planner needle_param_file PRIVATE needle_warnings)

  if(NOT CMAKE_CROSSCOMPILING)
    find_package(CLI11 REQUIRED)
    add_executable(plan_path plan_path_main.cpp)
    target_link_libraries(plan_path PRIVATE needle_path_file CLI11::CLI11 needle_warnings)
  endif()
endif()
