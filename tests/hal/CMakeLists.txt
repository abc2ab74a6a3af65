# HAL tests: in-process bus, CANopen master with the simulated nodes (lockstep), fault
# injection, SocketCAN on a real vcan0 (natively or inside User-Mode Linux via with_vcan0.sh).
needle_add_gtest(test_hal_in_process_bus SOURCES test_hal_in_process_bus.cpp
  LIBS needle_hal LABELS "unit")
needle_add_gtest(test_hal_master_lockstep SOURCES test_hal_master_lockstep.cpp
  LIBS needle_hal needle_sim_nodes LABELS "unit" TIMEOUT 300)
needle_add_gtest(test_hal_drive_watchdog SOURCES test_hal_drive_watchdog.cpp
  LIBS needle_hal needle_sim_nodes LABELS "unit" TIMEOUT 120)

add_library(needle_test_dbc STATIC dbc_parser.cpp)
target_include_directories(needle_test_dbc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_test_dbc PUBLIC needle_firmware PRIVATE needle_warnings)
needle_add_gtest(test_hal_dbc SOURCES test_hal_dbc.cpp LIBS needle_test_dbc needle_firmware LABELS "unit")
target_compile_definitions(test_hal_dbc PRIVATE NEEDLE_DBC_PATH="${NEEDLE_DBC_FILE}")

# ---- vcan0 (label vcan): every command runs through with_vcan0.sh ---------------------------
# Host builds only: inside User-Mode Linux the binary runs from the host filesystem.
if(NOT CMAKE_CROSSCOMPILING)
  function(needle_add_vcan_test name)
    cmake_parse_arguments(ARG "" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
    add_test(NAME ${name} COMMAND bash ${NEEDLE_WITH_VCAN0} ${ARG_COMMAND})
    set_tests_properties(${name} PROPERTIES LABELS "vcan;${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
      RESOURCE_LOCK vcan0)
  endfunction()

  add_executable(test_hal_socketcan_vcan test_hal_socketcan_vcan.cpp)
  target_link_libraries(test_hal_socketcan_vcan PRIVATE needle_hal GTest::gtest_main needle_warnings)
  needle_add_vcan_test(test_hal_socketcan_vcan COMMAND $<TARGET_FILE:test_hal_socketcan_vcan>
    LABELS "fault" TIMEOUT 300)

  if(TARGET needle_sim_nodes_main)
    add_executable(test_hal_vcan_lockstep test_hal_vcan_lockstep.cpp)
    target_link_libraries(test_hal_vcan_lockstep PRIVATE needle_hal needle_test_dbc GTest::gtest_main needle_warnings)
    target_compile_definitions(test_hal_vcan_lockstep PRIVATE NEEDLE_DBC_PATH="${NEEDLE_DBC_FILE}"
      NEEDLE_SIM_NODES="$<TARGET_FILE:needle_sim_nodes_main>")
    add_dependencies(test_hal_vcan_lockstep needle_sim_nodes_main)
    needle_add_vcan_test(test_hal_vcan_lockstep COMMAND $<TARGET_FILE:test_hal_vcan_lockstep>
      LABELS "integration" TIMEOUT 900)
    # An independent client: Debian's python3-can (/usr/bin/python3) drives joint A1.
    needle_add_vcan_test(test_hal_vcan_python_can_client
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/run_python_client.sh $<TARGET_FILE:needle_sim_nodes_main>
      LABELS "integration" TIMEOUT 600)
  endif()
endif()

needle_add_gtest(test_hal_fault_injection SOURCES test_hal_fault_injection.cpp
  LIBS needle_hal needle_sim_nodes LABELS "unit;fault" TIMEOUT 300)
