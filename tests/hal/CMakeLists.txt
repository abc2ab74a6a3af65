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
    # 77: NEEDLE_VCAN_MODE forced a path this machine does not have (with_vcan0.sh says why).
    set_tests_properties(${name} PROPERTIES LABELS "vcan;${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
      RESOURCE_LOCK vcan0 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED vcan0)
  endfunction()

  # Runs first (fixture vcan0): finds the path that gives vcan0 here and says which. Where Debian's
  # UML panics (CPUs with AMX) this builds the UML kernel once (~10 CPU-minutes, cached), so the
  # short timeouts of the tests below never cut a build.
  add_test(NAME test_vcan_available COMMAND bash ${NEEDLE_WITH_VCAN0} true)
  set_tests_properties(test_vcan_available PROPERTIES LABELS "vcan" TIMEOUT 3600
    RESOURCE_LOCK vcan0 SKIP_RETURN_CODE 77 FIXTURES_SETUP vcan0)

  # One short test per way of getting vcan0 (native, Debian's UML, a UML built for this CPU):
  # can-utils round trip inside that path; a path this machine lacks is a skip with its reason.
  # uml-built skips unless a kernel is cached or NEEDLE_VCAN_MODE=uml-built (a build is ~10 CPU-min).
  foreach(path native uml uml-built)
    add_test(NAME test_vcan_path_${path}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/vcan_path_check.sh ${path} ${NEEDLE_WITH_VCAN0})
    set_tests_properties(test_vcan_path_${path} PROPERTIES LABELS "vcan" TIMEOUT 2400
      RESOURCE_LOCK vcan0 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED vcan0)
  endforeach()

  # with_vcan0.sh's choice of path and exit codes, with stand-in kernels that panic or hang.
  add_test(NAME test_vcan_with_vcan0_fallback
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/with_vcan0_fallback_check.sh ${NEEDLE_WITH_VCAN0})
  set_tests_properties(test_vcan_with_vcan0_fallback PROPERTIES LABELS "vcan;unit" TIMEOUT 300
    RESOURCE_LOCK vcan0 FIXTURES_REQUIRED vcan0)

  # The lossless bus capture the vcan tests record with (candump drops frames inside UML).
  add_executable(vcan_capture vcan/vcan_capture.cpp)  # candump_log is part of needle_hal
  target_link_libraries(vcan_capture PRIVATE needle_hal needle_warnings)
  needle_add_vcan_test(test_vcan_capture_counts_drops
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/capture_counts_drops.sh $<TARGET_FILE:vcan_capture>
    LABELS "integration" TIMEOUT 300)

  add_executable(test_hal_socketcan_vcan test_hal_socketcan_vcan.cpp)
  target_link_libraries(test_hal_socketcan_vcan PRIVATE needle_hal GTest::gtest_main needle_warnings)
  needle_add_vcan_test(test_hal_socketcan_vcan COMMAND $<TARGET_FILE:test_hal_socketcan_vcan>
    LABELS "fault" TIMEOUT 300)

  if(TARGET needle_sim_nodes_main)
    add_executable(test_hal_vcan_lockstep test_hal_vcan_lockstep.cpp)
    target_link_libraries(test_hal_vcan_lockstep PRIVATE needle_hal needle_test_dbc needle_test_can_bus_load
      GTest::gtest_main needle_warnings)
    target_compile_definitions(test_hal_vcan_lockstep PRIVATE NEEDLE_DBC_PATH="${NEEDLE_DBC_FILE}"
      NEEDLE_SIM_NODES="$<TARGET_FILE:needle_sim_nodes_main>" NEEDLE_VCAN_CAPTURE="$<TARGET_FILE:vcan_capture>")
    add_dependencies(test_hal_vcan_lockstep needle_sim_nodes_main vcan_capture)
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
needle_add_gtest(test_hal_master_identity SOURCES test_hal_master_identity.cpp
  LIBS needle_hal needle_sim_nodes LABELS "unit;fault" TIMEOUT 120)
