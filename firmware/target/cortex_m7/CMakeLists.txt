# Bare-metal image: the firmware core linked with a self-test main, no C library start-up.
add_executable(firmware_image startup.cpp image_main.cpp)
set_target_properties(firmware_image PROPERTIES SUFFIX ".elf")
target_link_libraries(firmware_image PRIVATE needle_firmware needle_firmware_rules)
target_link_options(firmware_image PRIVATE
  -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld -Wl,-Map=$<TARGET_FILE_DIR:firmware_image>/firmware_image.map)
set_target_properties(firmware_image PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
add_custom_command(TARGET firmware_image POST_BUILD
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:firmware_image> VERBATIM)

# Module self-tests (selftest_<module>.cpp) join the image automatically.
file(GLOB NEEDLE_SELFTEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/selftest_*.cpp)
target_sources(firmware_image PRIVATE ${NEEDLE_SELFTEST_SOURCES})

# Timing image: the kernels' fixed workload counted by QEMU's instruction counter
# (tests/cross/run_timing_qemu.sh), the Cortex-M7 side of tests/timing/kernel_timing_driver.cpp.
add_executable(firmware_timing_image startup.cpp timing_main.cpp)
set_target_properties(firmware_timing_image PROPERTIES SUFFIX ".elf")
target_link_libraries(firmware_timing_image PRIVATE needle_kernel_timing needle_firmware needle_firmware_rules)
target_link_options(firmware_timing_image PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
set_target_properties(firmware_timing_image PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
