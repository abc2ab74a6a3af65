# Tests of the GP's offline fit and evaluation (codegen/gp), wherever its library is built.
if(TARGET needle_gp_fit)
  needle_add_gtest(test_gp_fit SOURCES test_gp_fit.cpp LIBS needle_gp_fit LABELS "unit;oracle")
endif()
if(TARGET needle_gp_fit AND TARGET needle_motion)
  # A statistical evaluation of minutes of breathing: label "host" keeps it out of the qemu run
  # (13 min there); the firmware GP code runs under qemu through the oracle and drift tests.
  needle_add_gtest(test_gp_synthetic_accuracy SOURCES test_gp_synthetic_accuracy.cpp LIBS needle_gp_fit needle_motion
    LABELS "unit;host" TIMEOUT 1800)
  if(CMAKE_CROSSCOMPILING OR CMAKE_BUILD_TYPE STREQUAL "Debug")
    set_tests_properties(test_gp_synthetic_accuracy PROPERTIES ENVIRONMENT "NEEDLE_GP_ACCURACY_SECONDS=50")
  endif()
endif()

# The 18 real breathing traces (tests/data/real_traces): the predictor against the baselines at
# 150 and 300 ms. Host-only ("host"): minutes of fitting and evaluation, not for qemu or debug.
if(TARGET needle_gp_fit AND NOT CMAKE_CROSSCOMPILING)
  needle_add_gtest(test_real_trace_comparison SOURCES test_real_trace_comparison.cpp LIBS needle_gp_fit
    LABELS "host" TIMEOUT 1800)
  target_compile_definitions(test_real_trace_comparison PRIVATE
    NEEDLE_REAL_TRACES_DIR="${PROJECT_SOURCE_DIR}/tests/data/real_traces")
  needle_start_early(test_real_trace_comparison 100)
endif()
