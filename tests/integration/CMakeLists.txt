# Closed-loop integration tests (controller + simulator); need the runner library (host and
# aarch64 builds that have the simulator, the GP fit and the path planner).
if(TARGET needle_runner)
  # Predictive + reactive, 2 x 19 s simulated: host only (label host; qemu runs the short one).
  needle_add_gtest(test_closed_loop_direct SOURCES test_closed_loop_direct.cpp
    LIBS needle_runner LABELS "unit;alloc;host" TIMEOUT 1800)
  target_compile_definitions(test_closed_loop_direct PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # In-process CAN bus, 16 s simulated: host and aarch64 (qemu), compared with the host's figures.
  needle_add_gtest(test_closed_loop_short SOURCES test_closed_loop_short.cpp closed_loop_short_checks.cpp
    LIBS needle_runner LABELS "unit;alloc;cross" TIMEOUT 1800)
  target_compile_definitions(test_closed_loop_short PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The same run with the fast-gradient MPC solver (host only: ~10x the MPC cost).
  needle_add_gtest(test_closed_loop_fast_gradient SOURCES test_closed_loop_fast_gradient.cpp closed_loop_short_checks.cpp
    LIBS needle_runner LABELS "unit;alloc;host" TIMEOUT 1800)
  target_compile_definitions(test_closed_loop_fast_gradient PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A real breathing trace, 2 x 40 s simulated, with and without the innovation calibration.
  needle_add_gtest(test_closed_loop_real_trace SOURCES test_closed_loop_real_trace.cpp
    LIBS needle_runner LABELS "unit;host" TIMEOUT 1800)
  target_compile_definitions(test_closed_loop_real_trace PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Worst controller step() over a closed-loop run, in instructions (callgrind, deterministic).
if(TARGET needle_runner AND NOT CMAKE_CROSSCOMPILING)
  add_executable(closed_loop_budget_driver closed_loop_budget_driver.cpp)
  target_compile_definitions(closed_loop_budget_driver PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(closed_loop_budget_driver PRIVATE needle_runner needle_warnings)
  # Budget: the aim, 2e6 instructions; measured worst step 1 811 333 (2600 steps: start-up,
  # approach, insertion start; Release, GCC 12, x86-64; mean 1 044 157; 1 955 954 and 1 109 146
  # with the knot grid alone, 2 182 124 and 1 258 386 before it, 2 723 926 before the four-row
  # backward solve). The worst step is a GP sample update (6 x kernel row, forward
  # solve, backward solve; the rank-1 drop of the oldest bin is spread over the next cycles, one
  # axis per cycle: 3 875 536 with all six at once) plus the outlier gate's prediction plus the
  # horizon means (the 150 ms variance is carried from the cycle before in such a cycle).
  needle_add_instruction_budget(timing_controller_step_instructions DRIVER closed_loop_budget_driver
    BUDGET 2000000 ARGS 13 ${NEEDLE_TEST_DATA_DIR}/closed_loop_gp_parameters_phase_clock.json)
  needle_start_early(timing_controller_step_instructions 60)
endif()

# Google Benchmark of step() in the closed loop, with the breakdown by stage (a hand-run tool:
# NEEDLE_BUILD_HAND_RUN_TOOLS, tests/CMakeLists.txt).
find_package(benchmark QUIET)
if(TARGET needle_runner AND benchmark_FOUND AND NEEDLE_BUILD_HAND_RUN_TOOLS)
  add_executable(bench_controller_step bench_controller_step.cpp)
  target_compile_definitions(bench_controller_step PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(bench_controller_step PRIVATE needle_runner benchmark::benchmark needle_warnings)
endif()

# The acceptance run on a real vcan0 (natively or in User-Mode Linux): default scenario,
# lockstep, predictive + reactive baseline, figures checked by check_summary.py.
if(NOT CMAKE_CROSSCOMPILING AND TARGET needle_insertion AND NEEDLE_WITH_VCAN0)
  add_test(NAME test_closed_loop_vcan
    COMMAND bash ${NEEDLE_WITH_VCAN0} bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/closed_loop_vcan.sh
            $<TARGET_FILE:needle_insertion> ${CMAKE_CURRENT_BINARY_DIR}/closed_loop_vcan)
  set_tests_properties(test_closed_loop_vcan PROPERTIES LABELS "vcan;integration" TIMEOUT 1200 RESOURCE_LOCK vcan0
    SKIP_RETURN_CODE 77 FIXTURES_REQUIRED vcan0)
  # The vcan0 tests hold one lock, so they run one after the other: started early, the other
  # core runs the rest meanwhile.
  needle_start_early(test_closed_loop_vcan 100)
endif()

# The runner's real-time mode (clock_nanosleep at Ts, SCHED_FIFO/mlockall or a warning), 3 s.
# Not in sanitizer builds: they run several times slower, so the 5 ms loop and the simulator
# thread fall behind and the heartbeat watchdogs rightly stop the run (seen on CI: heartbeat_lost).
if(NOT CMAKE_CROSSCOMPILING AND NOT NEEDLE_SANITIZE AND TARGET needle_insertion)
  add_test(NAME test_runner_real_time
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_time_smoke.sh $<TARGET_FILE:needle_insertion>
            ${NEEDLE_TEST_DATA_DIR}/closed_loop_gp_parameters_phase_clock.json ${CMAKE_CURRENT_BINARY_DIR}/real_time_smoke)
  set_tests_properties(test_runner_real_time PROPERTIES LABELS "integration" TIMEOUT 120)
endif()

# The product as its own process (needle_controller) against lbr_sim on vcan0 (inside
# with_vcan0.sh): lockstep figures equal to the in-process runner's; real time within 2 x of
# lockstep; kill -9 mid-insertion (drives stop and brake within their consumer time) and restart.
if(NOT CMAKE_CROSSCOMPILING AND NEEDLE_WITH_VCAN0 AND TARGET needle_controller AND TARGET lbr_sim
   AND TARGET score_run AND TARGET needle_insertion AND TARGET plan_path)
  set(two_process_gp ${NEEDLE_TEST_DATA_DIR}/closed_loop_gp_parameters_phase_clock.json)
  foreach(name two_process_lockstep two_process_real_time kill_controller)
    add_test(NAME test_${name}_vcan
      COMMAND bash ${NEEDLE_WITH_VCAN0} bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan/${name}.sh ${CMAKE_BINARY_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/${name} ${two_process_gp})
    # 77: the real-time ones skip (with the measured lateness) on a host too loaded for a 5 ms loop.
    set_tests_properties(test_${name}_vcan PROPERTIES LABELS "vcan;integration" TIMEOUT 900 RESOURCE_LOCK vcan0
      SKIP_RETURN_CODE 77)
  endforeach()
  needle_start_early(test_two_process_lockstep_vcan 50)  # the vcan0 lock: see above
  # The real-time ones: User-Mode Linux at host SCHED_FIFO 1, on one host CPU
  # (hal/socketcan/with_vcan0.sh says why). RUN_SERIAL: that UML takes its CPU from whatever
  # else runs there (CI: a lockstep fault-campaign run beside it lost 3 feedbacks in a row to the
  # starved simulator thread and stopped before its fault), and a 5 ms loop needs the machine.
  set_tests_properties(test_two_process_real_time_vcan test_kill_controller_vcan PROPERTIES
    ENVIRONMENT "NEEDLE_UML_RT_PRIORITY=1;NEEDLE_UML_CPU=last" RUN_SERIAL TRUE)
endif()

# The kill test's checker on logs made by the test: each broken rule fails it (runs where the kill
# test itself skips, on a host too loaded for a 5 ms loop).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME test_check_kill_rules
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vcan/test_check_kill.py)
  set_tests_properties(test_check_kill_rules PROPERTIES LABELS "integration;host" TIMEOUT 60)
endif()

# needle_controller refuses bad files and options with a clear message before touching the bus.
if(NOT CMAKE_CROSSCOMPILING AND TARGET needle_controller AND TARGET plan_path)
  add_test(NAME test_needle_controller_refuses_bad_input
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/needle_controller_refuses.sh ${CMAKE_BINARY_DIR}
            ${NEEDLE_TEST_DATA_DIR}/closed_loop_gp_parameters_phase_clock.json ${CMAKE_CURRENT_BINARY_DIR}/refuses)
  set_tests_properties(test_needle_controller_refuses_bad_input PROPERTIES LABELS "integration" TIMEOUT 120)
endif()

# Real time vs lockstep over the in-process bus (16 s of wall clock; label host: not under qemu
# or the sanitizers, whose slowdown a 5 ms loop cannot absorb).
if(NOT CMAKE_CROSSCOMPILING AND NOT NEEDLE_SANITIZE AND TARGET needle_insertion AND TARGET plan_path)
  add_test(NAME test_runner_real_time_vs_lockstep
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_time_vs_lockstep.sh ${CMAKE_BINARY_DIR}
            ${NEEDLE_TEST_DATA_DIR}/closed_loop_gp_parameters_phase_clock.json ${CMAKE_CURRENT_BINARY_DIR}/real_time_vs_lockstep)
  set_tests_properties(test_runner_real_time_vs_lockstep PROPERTIES LABELS "integration;host" TIMEOUT 300)
endif()
