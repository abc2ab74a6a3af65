# needle_motion: synthetic breathing traces (library; the simulator's tracker node reuses it)
# and the breathing_trace command (host only: CLI11).
add_library(needle_motion STATIC breathing_motion.cpp)
target_include_directories(needle_motion PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_motion PUBLIC needle_trace PRIVATE needle_warnings)

if(NOT CMAKE_CROSSCOMPILING)
  find_package(CLI11 REQUIRED)
  add_executable(breathing_trace breathing_trace_main.cpp)
  target_link_libraries(breathing_trace PRIVATE needle_motion CLI11::CLI11 needle_warnings)
endif()
