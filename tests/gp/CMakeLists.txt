# Tests of the GP predictor (firmware/gp); its offline fit (codegen/gp) is tested in
# tests/codegen/gp.
needle_add_gtest(test_gp_oracle SOURCES test_gp_oracle.cpp LIBS needle_firmware LABELS "unit;oracle")
needle_add_gtest(test_sliding_window_drift SOURCES test_sliding_window_drift.cpp LIBS needle_firmware
  LABELS "unit" TIMEOUT 3000)
if(CMAKE_CROSSCOMPILING)
  # Under qemu a shorter run; optimised host builds run the full 10^6 updates (~30 s).
  set_tests_properties(test_sliding_window_drift PROPERTIES ENVIRONMENT "NEEDLE_GP_SLIDING_UPDATES=20000")
elseif(CMAKE_BUILD_TYPE STREQUAL "Debug" OR NEEDLE_SANITIZE)
  # (ASan+UBSan: 10^6 updates took 17.5 min in CI; the release build runs the full count.)
  # -O0 makes an update ~40x slower (~1 ms): 10^5 updates keep the debug run near two minutes.
  set_tests_properties(test_sliding_window_drift PROPERTIES ENVIRONMENT "NEEDLE_GP_SLIDING_UPDATES=100000")
endif()
needle_add_gtest(test_band_calibration SOURCES test_band_calibration.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_innovation_calibration SOURCES test_innovation_calibration.cpp LIBS needle_firmware
  LABELS "unit")
needle_add_gtest(test_window_trim SOURCES test_window_trim.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_sliding_window_bins SOURCES test_sliding_window_bins.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_gp_kernel SOURCES test_gp_kernel.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_motion_predictor SOURCES test_motion_predictor.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_breathing_phase_clock SOURCES test_breathing_phase_clock.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_hermite_horizon SOURCES test_hermite_horizon.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_prediction_stack SOURCES test_prediction_stack.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_gp_alloc SOURCES test_gp_alloc.cpp LIBS needle_firmware LABELS "alloc")

# Instruction budget of the worst GP cycle (callgrind counts are repeatable; wall clock is not),
# with the project's runner (tests/timing/run_callgrind_budget.sh). Host, optimised builds only:
# that is where the budget was measured (and valgrind's header is not in the cross sysroot);
# needle_add_instruction_budget skips sanitizer builds.
find_program(NEEDLE_VALGRIND valgrind)
if(NEEDLE_VALGRIND AND NOT CMAKE_CROSSCOMPILING)
  add_executable(gp_cycle_driver gp_cycle_driver.cpp)
  target_link_libraries(gp_cycle_driver PRIVATE needle_firmware needle_warnings)
  if(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
    # Budgets = measured worst cycle + 15 % (Release, GCC 12, glibc 2.36, x86-64):
    # one sample per arrival: worst 1 735 494 (mean 1 209 886) over 120 cycles; two samples
    # arriving together: worst 2 256 340 (jobs kept out of the sample cycles, eight-row solves;
    # 2 212 198 and 2 972 288 with the knot grid alone; 2 223 558 and 2 976 586 before it; 2 471 078 and 3 224 106 with knots
    # 25 ms apart; 2 768 830 and 3 762 230 before the four-row backward solve,
    # 3 878 565 and 4 869 982 with all six drops of the oldest bin in the sample's cycle).
    foreach(case "1;1996000" "2;2595000")
      list(GET case 0 per_arrival)
      list(GET case 1 budget)
      needle_add_instruction_budget(gp_cycle_instruction_budget_${per_arrival} DRIVER gp_cycle_driver
        BUDGET ${budget} ARGS 120 ${per_arrival} TIMEOUT 900)
    endforeach()
  endif()
endif()
