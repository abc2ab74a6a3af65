# Tests of firmware/can: codec, E2E, CiA 402, tracker reassembly, bus load, DBC consistency.
needle_add_gtest(test_can_e2e SOURCES test_can_e2e.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_codec_roundtrip SOURCES test_can_codec_roundtrip.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_malformed SOURCES test_can_malformed.cpp LIBS needle_firmware LABELS "unit;fault")
needle_add_gtest(test_can_cia402 SOURCES test_can_cia402.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_tracker_assembler SOURCES test_can_tracker_assembler.cpp LIBS needle_firmware LABELS "unit;fault")
needle_add_gtest(test_can_bus_load SOURCES test_can_bus_load.cpp LIBS needle_test_can_bus_load needle_firmware
  LABELS "unit")
needle_add_gtest(test_can_torque_quantisation_budget SOURCES test_can_torque_quantisation_budget.cpp
  LIBS needle_firmware LABELS "unit;oracle")
needle_add_gtest(test_can_alloc SOURCES test_can_alloc.cpp LIBS needle_firmware LABELS "unit;alloc")

# The one frame table (codegen/can/frame_table.json): generated layout against generated DBC,
# and the checked-in DBC byte for byte what the table gives (it is checked in so CAN tools and
# reviewers read it without a build).
needle_add_gtest(test_can_frame_table SOURCES test_can_frame_table.cpp LIBS needle_test_dbc needle_firmware
  LABELS "unit")
target_compile_definitions(test_can_frame_table PRIVATE NEEDLE_DBC_PATH="${NEEDLE_DBC_FILE}")
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME can_dbc_generated
  COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/codegen/can/generate_can_layout.py
          ${PROJECT_SOURCE_DIR}/codegen/can/frame_table.json --check-dbc ${NEEDLE_DBC_FILE})
set_tests_properties(can_dbc_generated PROPERTIES LABELS "unit;host")
