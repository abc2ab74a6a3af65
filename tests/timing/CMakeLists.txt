# The kernels' fixed timing workload (firmware/target/timing/kernel_timing.hpp) counted on the
# host by callgrind; the Cortex-M7 counts of the same workload are gated in tests/cross
# (cortex_m7_kernel_timing_qemu). Host, optimised, non-sanitizer builds with valgrind only.
find_program(NEEDLE_VALGRIND valgrind)
if(NEEDLE_VALGRIND AND NOT CMAKE_CROSSCOMPILING AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  add_executable(kernel_timing_driver kernel_timing_driver.cpp)
  target_link_libraries(kernel_timing_driver PRIVATE needle_kernel_timing needle_warnings)
  target_include_directories(kernel_timing_driver PRIVATE ${PROJECT_SOURCE_DIR})
  # Budgets = measured worst region + 15 % (Release, GCC 12, x86-64), see firmware/target/timing.
  # MPC: worst 894 613 instructions with the face method from the warm start (900 042 with the
  # solver's rules for a joint held on its limit alone)
  # (firmware/mpc/README.md, Solver), 921 118 with the Newton step's face system by a Riccati
  # recursion and the exact solve's QR kept inside the rows' supports (1 266 505 with the
  # Riccati step alone, 2 155 442 with the dense face Cholesky, 16 605 044 when the stress half
  # softened its QPs).
  needle_add_instruction_budget(kernel_timing_mpc_instructions DRIVER kernel_timing_driver
    BUDGET 1060000 ARGS mpc)
  # GP cycle and whole controller step: worst 1 184 292 and 1 941 144 with the stack, its
  # deferred jobs kept out of the cycles that insert a sample, eight-row triangular solves, the
  # gate's solve reused by the insert, and the horizon's knots on a 50 ms grid with their kernel
  # rows kept (firmware/target/timing/README.md has the steps: 1 668 700 and 2 441 411 with the
  # knot grid alone; 1 850 436 and 2 719 064 before it; 3 508 562 and 4 379 289 with all six
  # drops of the oldest bin at once). The controller step with the MPC's Riccati face step and
  # the hold workload's plant on the controller's actuation delay: 1 415 987 (1 587 078 before
  # the plant's fix, whose timing had put the loop into a limit cycle on the acceleration bounds).
  # The GP's budget is the measured worst + 15 %; the controller's is the target set for a
  # Cortex-M7 cycle's x86-64 count, 2.0 M.
  needle_add_instruction_budget(kernel_timing_gp_instructions DRIVER kernel_timing_driver
    BUDGET 1362000 ARGS gp)
  needle_add_instruction_budget(kernel_timing_controller_instructions DRIVER kernel_timing_driver
    BUDGET 2000000 ARGS controller)
  # The whole controller step with every joint pressed against a position limit (the stress
  # workload: the CLIK holds joints at their reference limits, 1 mrad inside, in 738 of 800
  # cycles): worst 1 727 639, gated at the same 2.0 M target. 4 826 857 when the CLIK clamped
  # positions onto the limits and kept their outward velocities (the MPC then pressed the joints
  # on their rows in 614 cycles), 3 925 508 with the lock but no margin (firmware/target/timing/
  # README.md); 8 980 158 with the MPC of two commits before, which hit its caps there.
  needle_add_instruction_budget(kernel_timing_controller_limits_instructions
    DRIVER kernel_timing_driver BUDGET 2000000 ARGS controller-limits)
endif()
