# The product: needle_controller, the controller's own Linux process on a SocketCAN bus (host and
# aarch64). needle_app: file loading, the sessions (run, record) and the cycle log, also used by
# the scorer (sim_host/runner/score_run reads the cycle log).
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT TARGET needle_gp_fit OR NOT TARGET needle_path_file)
  message(STATUS "hal/app: needs Linux, needle_gp_fit and needle_path_file; needle_controller not built")
  return()
endif()
add_library(needle_app STATIC product_setup.cpp telemetry_log.cpp controller_session.cpp supervisor_json.cpp)
target_include_directories(needle_app PUBLIC ${PROJECT_SOURCE_DIR})
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(needle_app PUBLIC needle_hal needle_gp_fit needle_path_file needle_trace needle_firmware
  nlohmann_json::nlohmann_json PRIVATE needle_warnings)

# CLI11 is header-only: the cross build takes Debian's copy through a folder holding only its headers.
find_path(NEEDLE_CLI11_HEADER_DIR CLI/CLI.hpp PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
if(NEEDLE_CLI11_HEADER_DIR)
  set(cli11_include ${CMAKE_CURRENT_BINARY_DIR}/cli11_include)
  file(MAKE_DIRECTORY ${cli11_include})
  file(CREATE_LINK ${NEEDLE_CLI11_HEADER_DIR}/CLI ${cli11_include}/CLI SYMBOLIC)
  add_executable(needle_controller needle_controller_main.cpp)
  target_include_directories(needle_controller SYSTEM PRIVATE ${cli11_include})
  target_link_libraries(needle_controller PRIVATE needle_app needle_warnings)
else()
  message(STATUS "CLI11 not found (apt-get install libcli11-dev): needle_controller not built")
endif()
