# Tests of firmware/can: codec, E2E, CiA 402, tracker reassembly, bus load, DBC consistency.
needle_add_gtest(test_can_e2e SOURCES test_can_e2e.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_codec_roundtrip SOURCES test_can_codec_roundtrip.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_malformed SOURCES test_can_malformed.cpp LIBS needle_firmware LABELS "unit;fault")
needle_add_gtest(test_can_cia402 SOURCES test_can_cia402.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_tracker_assembler SOURCES test_can_tracker_assembler.cpp LIBS needle_firmware LABELS "unit;fault")
needle_add_gtest(test_can_bus_load SOURCES test_can_bus_load.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_can_torque_quantisation_budget SOURCES test_can_torque_quantisation_budget.cpp
  LIBS needle_firmware LABELS "unit;oracle")
needle_add_gtest(test_can_alloc SOURCES test_can_alloc.cpp LIBS needle_firmware LABELS "unit;alloc")
