# The kernels' fixed timing workload (firmware/target/timing/kernel_timing.hpp) counted on the
# host by callgrind; the Cortex-M7 counts of the same workload are gated in tests/cross
# (cortex_m7_kernel_timing_qemu). Host, optimised, non-sanitizer builds with valgrind only.
find_program(NEEDLE_VALGRIND valgrind)
if(NEEDLE_VALGRIND AND NOT CMAKE_CROSSCOMPILING AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  add_executable(kernel_timing_driver kernel_timing_driver.cpp)
  target_link_libraries(kernel_timing_driver PRIVATE needle_kernel_timing needle_warnings)
  target_include_directories(kernel_timing_driver PRIVATE ${PROJECT_SOURCE_DIR})
  # Budgets = measured worst region + 15 % (Release, GCC 12, x86-64), see firmware/target/timing.
  # MPC: worst 2 155 442 instructions with the terminal braking rows, the polish's row drop,
  # velocity-row runs eliminated in the exact solve and the 4-row Cholesky (2 724 912 before the
  # last two, 16 605 044 when the stress half softened its QPs and reached the Newton cap).
  needle_add_instruction_budget(kernel_timing_mpc_instructions DRIVER kernel_timing_driver
    BUDGET 2479000 ARGS mpc)
  # GP cycle and whole controller step: worst 1 668 700 and 2 441 411 with the stack, the oldest
  # bin's drop spread over six cycles (one axis per cycle), the four-row backward solve and
  # horizon knots on a 50 ms grid with their kernel rows kept (1 850 436 and 2 719 064 computing
  # them every cycle; 2 097 957 and 2 966 576 with knots 25 ms apart; 2 389 956 and 3 269 779
  # before the four-row solve; 3 508 562 and 4 379 289 with all six drops at once).
  needle_add_instruction_budget(kernel_timing_gp_instructions DRIVER kernel_timing_driver
    BUDGET 1919000 ARGS gp)
  needle_add_instruction_budget(kernel_timing_controller_instructions DRIVER kernel_timing_driver
    BUDGET 2808000 ARGS controller)
endif()
