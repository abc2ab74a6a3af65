# Checks of the bare-metal Cortex-M7 image (built in the cortex-m7 preset).
add_test(NAME cortex_m7_image_symbols
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_image_symbols.sh
          ${CMAKE_NM} ${CMAKE_SIZE} $<TARGET_FILE:firmware_image>)
set_tests_properties(cortex_m7_image_symbols PROPERTIES LABELS "cross")

add_test(NAME cortex_m7_image_selftest_qemu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_image_qemu.sh $<TARGET_FILE:firmware_image>)
set_tests_properties(cortex_m7_image_selftest_qemu PROPERTIES LABELS "cross" TIMEOUT 300)
