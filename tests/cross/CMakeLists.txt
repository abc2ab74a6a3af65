# Checks of the bare-metal Cortex-M7 image (built in the cortex-m7 preset).
add_test(NAME cortex_m7_image_symbols
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_image_symbols.sh
          ${CMAKE_NM} ${CMAKE_SIZE} $<TARGET_FILE:firmware_image>)
set_tests_properties(cortex_m7_image_symbols PROPERTIES LABELS "cross")

add_test(NAME cortex_m7_image_selftest_qemu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image_qemu.sh $<TARGET_FILE:firmware_image>)
set_tests_properties(cortex_m7_image_selftest_qemu PROPERTIES LABELS "cross" TIMEOUT 300)

# The check must be able to fail: an image that calls malloc and new is rejected.
add_executable(heap_user_image ${PROJECT_SOURCE_DIR}/firmware/target/cortex_m7/startup.cpp heap_user.cpp)
set_target_properties(heap_user_image PROPERTIES SUFFIX ".elf")
target_include_directories(heap_user_image PRIVATE ${PROJECT_SOURCE_DIR})
target_link_options(heap_user_image PRIVATE -T${PROJECT_SOURCE_DIR}/firmware/target/cortex_m7/mps2_an500.ld)
add_test(NAME cortex_m7_symbol_check_detects_heap
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_image_symbols.sh
          ${CMAKE_NM} ${CMAKE_SIZE} $<TARGET_FILE:heap_user_image>)
set_tests_properties(cortex_m7_symbol_check_detects_heap PROPERTIES LABELS "cross" WILL_FAIL TRUE)

# The kernels' fixed workload on the Cortex-M7, counted by QEMU's instruction counter (the host
# counts the same workload in tests/timing). Budgets = measured worst + 15 %, Thumb-2
# instructions (arm-none-eabi-g++ 12, Release -O3, toolchains/cortex-m7.cmake): MPC step (worst
# 1 085 697 with the Newton step's face system by a Riccati recursion and the exact solve's QR
# inside the rows' supports, 1 572 984 with the Riccati step alone, 2 597 440 with the dense
# face Cholesky, 3 413 332 with the terminal braking rows alone, 19 855 983 before), GP cycle (worst 1 584 504 with the stack, its jobs kept
# out of the sample cycles, eight-row triangular solves, the gate's solve reused and the
# horizon's knots on a 50 ms grid with their rows kept; 2 615 160 with the knot grid alone,
# 2 848 763 before it, 4 279 065 with all six drops at once), whole controller step (worst
# 1 751 227 with the hold workload's plant on the controller's actuation delay; 1 952 150 with
# the Riccati face step; 2 351 356; 3 285 930; 3 660 056; 5 074 197): its budget is the target,
# 2.5 M. The whole controller step pressed against the position limits: worst 2 047 951 with the
# CLIK holding joints at their reference limits (5 923 650 when it clamped onto the limits with
# outward velocities; firmware/target/timing/README.md), gated at the same 2.5 M target.
add_test(NAME cortex_m7_kernel_timing_qemu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_timing_qemu.sh $<TARGET_FILE:firmware_timing_image>
          1249000 1822000 2500000 2500000)
set_tests_properties(cortex_m7_kernel_timing_qemu PROPERTIES LABELS "cross;timing" TIMEOUT 900)
add_test(NAME cortex_m7_timing_image_symbols
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_image_symbols.sh
          ${CMAKE_NM} ${CMAKE_SIZE} $<TARGET_FILE:firmware_timing_image>)
set_tests_properties(cortex_m7_timing_image_symbols PROPERTIES LABELS "cross")

# The stack check must be able to fail: an image that uses 80 of its 96 KiB of stack is rejected
# by startup.cpp's high-water mark (more than 3/4 used).
add_executable(stack_hog_image ${PROJECT_SOURCE_DIR}/firmware/target/cortex_m7/startup.cpp stack_hog.cpp)
set_target_properties(stack_hog_image PROPERTIES SUFFIX ".elf")
target_include_directories(stack_hog_image PRIVATE ${PROJECT_SOURCE_DIR})
target_link_options(stack_hog_image PRIVATE -T${PROJECT_SOURCE_DIR}/firmware/target/cortex_m7/mps2_an500.ld)
add_test(NAME cortex_m7_stack_check_detects_overuse
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image_qemu.sh $<TARGET_FILE:stack_hog_image>)
set_tests_properties(cortex_m7_stack_check_detects_overuse PROPERTIES LABELS "cross" TIMEOUT 300
  PASS_REGULAR_EXPRESSION "FAIL stack: more than 3/4 used")
