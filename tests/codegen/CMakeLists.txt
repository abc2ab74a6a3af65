# Tests of the host-side libraries under codegen/ (trace format, parameter files).
needle_add_gtest(test_trace SOURCES test_trace.cpp LIBS needle_trace LABELS "unit")
needle_add_gtest(test_param_file SOURCES test_param_file.cpp LIBS needle_param_file LABELS "unit")
