needle_add_gtest(test_supervisor SOURCES test_supervisor.cpp LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_controller_parts SOURCES test_controller_parts.cpp LIBS needle_firmware LABELS "unit")
