# The kernels' fixed timing workload (kernel_timing.hpp): built for every target, measured on the
# host by tests/timing/kernel_timing_driver.cpp (callgrind) and on the Cortex-M7 by
# firmware/target/cortex_m7/timing_main.cpp (QEMU instruction counter).
add_library(needle_kernel_timing STATIC kernel_timing.cpp)
target_link_libraries(needle_kernel_timing PUBLIC needle_firmware PRIVATE needle_firmware_rules)
