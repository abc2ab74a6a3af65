# Fault scenarios closed loop: controller vs the simulated LBR on the in-process CAN
# bus, lockstep, the fault started during the insertion; each test prints a row of the fault
# table (fault | expected | measured reaction | max tip error vs truth | limits). Label "fault".
# Host builds with the runner only (the scenarios need the simulator, the path planner and the
# GP parameter file reader).
if(NOT TARGET needle_runner)
  return()
endif()

add_library(needle_fault_run STATIC fault_run.cpp)
target_compile_definitions(needle_fault_run PUBLIC NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  NEEDLE_TEST_DATA_DIR="${NEEDLE_TEST_DATA_DIR}")
target_link_libraries(needle_fault_run PUBLIC needle_runner GTest::gtest PRIVATE needle_warnings)

# Label "host" too: about 70 s of closed loops natively would be ~16 min under qemu and several
# under the sanitizers, which would push CI past its limit; the closed loop itself runs under qemu
# and ASan in tests/integration, and the parameter-file test below runs under ASan too.
function(needle_add_fault_test name)
  add_executable(${name} ${name}.cpp fault_main.cpp)
  target_link_libraries(${name} PRIVATE needle_fault_run GTest::gtest needle_warnings)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "fault;host" TIMEOUT 600)
endfunction()

needle_add_fault_test(test_fault_tracker)
needle_add_fault_test(test_fault_bus)
needle_add_fault_test(test_fault_controller)
needle_add_fault_test(test_fault_soak)  # 120 s simulated; NEEDLE_SOAK_S=3600 for the full hour
# Randomised campaign: 50 runs in CI; the 500-run version carries the label "long", which the
# host-release test preset excludes (run it with `ctest --test-dir build/host-release -L long`).
needle_add_fault_test(test_fault_campaign)
needle_start_early(test_fault_campaign 110)
add_test(NAME test_fault_campaign_long COMMAND test_fault_campaign)
set_tests_properties(test_fault_campaign_long PROPERTIES LABELS "fault;host;long" TIMEOUT 7200
  ENVIRONMENT "NEEDLE_CAMPAIGN_RUNS=500")

# The runner refusing broken parameter files at start-up (runs the needle_insertion binary; not
# under qemu, where a test cannot start a second target binary).
if(TARGET needle_insertion AND NOT CMAKE_CROSSCOMPILING)
  add_executable(test_fault_param_files test_fault_param_files.cpp)
  target_compile_definitions(test_fault_param_files PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NEEDLE_TEST_DATA_DIR="${NEEDLE_TEST_DATA_DIR}" NEEDLE_INSERTION_EXE="$<TARGET_FILE:needle_insertion>")
  target_link_libraries(test_fault_param_files PRIVATE needle_param_file nlohmann_json::nlohmann_json GTest::gtest_main needle_warnings)
  add_dependencies(test_fault_param_files needle_insertion)
  add_test(NAME test_fault_param_files COMMAND test_fault_param_files)
  set_tests_properties(test_fault_param_files PROPERTIES LABELS "fault" TIMEOUT 300)
endif()

# Command-line checks of the GP tools: out-of-range arguments are refused by the argument
# parser (the message names the range), before any file is read.
if(TARGET gp_fit AND TARGET gp_eval AND NOT CMAKE_CROSSCOMPILING)
  foreach(args "--window;0" "--window;100000" "--spacing-ms;-10")
    string(REPLACE ";" "_" name "${args}")
    add_test(NAME gp_fit_refuses${name} COMMAND gp_fit --trace /nonexistent.csv --out /nonexistent/p.json ${args})
    set_tests_properties(gp_fit_refuses${name} PROPERTIES LABELS "fault" PASS_REGULAR_EXPRESSION "not in range")
  endforeach()
  add_test(NAME gp_eval_refuses_horizon_0 COMMAND gp_eval --trace /nonexistent.csv --horizon-ms 0)
  set_tests_properties(gp_eval_refuses_horizon_0 PROPERTIES LABELS "fault" PASS_REGULAR_EXPRESSION "not in range")
endif()
