# Simulator tests: rigid-body plant (vs the robot model's inverse dynamics, energy, brakes,
# saturation, encoder, KDL gravity oracle), tracker source, scenario files, fault-injecting and
# logging ports, and the assembled simulator with the HAL's robot interface (lockstep, in-process).
needle_add_gtest(test_sim_rigid_body_plant SOURCES test_sim_rigid_body_plant.cpp
  LIBS needle_sim LABELS "unit;oracle" TIMEOUT 300)
needle_add_gtest(test_sim_tracker_source SOURCES test_sim_tracker_source.cpp
  LIBS needle_sim LABELS "unit" TIMEOUT 300)
needle_add_gtest(test_sim_scenario SOURCES test_sim_scenario.cpp LIBS needle_sim LABELS "unit")
target_compile_definitions(test_sim_scenario PRIVATE NEEDLE_DEFAULT_SCENARIO="${NEEDLE_DEFAULT_SCENARIO}")
needle_add_gtest(test_sim_fault_port SOURCES test_sim_fault_port.cpp LIBS needle_sim LABELS "unit;fault")
needle_add_gtest(test_sim_simulator_lockstep SOURCES test_sim_simulator_lockstep.cpp
  LIBS needle_sim LABELS "unit;fault" TIMEOUT 600)
target_compile_definitions(test_sim_simulator_lockstep PRIVATE NEEDLE_DEFAULT_SCENARIO="${NEEDLE_DEFAULT_SCENARIO}")

# lbr_sim on a real vcan0 (natively or inside User-Mode Linux), with can-utils as the master.
if(NOT CMAKE_CROSSCOMPILING AND TARGET lbr_sim AND TARGET vcan_capture AND NEEDLE_WITH_VCAN0)
  add_test(NAME test_sim_lbr_sim_vcan
    COMMAND bash ${NEEDLE_WITH_VCAN0} bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/lbr_sim_vcan_smoke.sh $<TARGET_FILE:lbr_sim>
            $<TARGET_FILE:vcan_capture>)
  set_tests_properties(test_sim_lbr_sim_vcan PROPERTIES LABELS "vcan;integration" TIMEOUT 300 RESOURCE_LOCK vcan0
    SKIP_RETURN_CODE 77 FIXTURES_REQUIRED vcan0)
endif()

# Real-time node clock: 10 s of SYNCs cover 10 +- 0.1 s of plant time (wall clock; host only).
needle_add_gtest(test_sim_node_host_real_time SOURCES test_sim_node_host_real_time.cpp
  LIBS needle_sim_nodes needle_hal LABELS "unit;host" TIMEOUT 120)
