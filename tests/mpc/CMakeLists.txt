# Tests of the tracking MPC (issue 4).
add_library(needle_mpc_test_oracle STATIC mpc_oracle_data.cpp)
target_link_libraries(needle_mpc_test_oracle PUBLIC needle_firmware needle_test_support GTest::gtest
  PRIVATE needle_warnings)

needle_add_gtest(test_mpc_oracle_steps SOURCES test_mpc_oracle_steps.cpp
  LIBS needle_mpc_test_oracle LABELS "unit;oracle")
needle_add_gtest(test_mpc_closed_loop SOURCES test_mpc_closed_loop.cpp
  LIBS needle_mpc_test_oracle LABELS "unit;oracle;alloc")
