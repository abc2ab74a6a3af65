needle_add_gtest(test_supervisor SOURCES test_supervisor.cpp LIBS needle_firmware LABELS "unit")
