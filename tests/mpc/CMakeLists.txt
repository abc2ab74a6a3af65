# Tests of the tracking MPC (issue 4).
add_library(needle_mpc_test_oracle STATIC mpc_oracle_data.cpp)
target_link_libraries(needle_mpc_test_oracle PUBLIC needle_firmware needle_test_support GTest::gtest
  PRIVATE needle_warnings)

needle_add_gtest(test_mpc_oracle_steps SOURCES test_mpc_oracle_steps.cpp
  LIBS needle_mpc_test_oracle LABELS "unit;oracle")
needle_add_gtest(test_mpc_closed_loop SOURCES test_mpc_closed_loop.cpp
  LIBS needle_mpc_test_oracle LABELS "unit;oracle;alloc")

add_library(needle_mpc_test_reference STATIC dense_qp_reference.cpp)
target_link_libraries(needle_mpc_test_reference PUBLIC Eigen3::Eigen PRIVATE needle_warnings)
target_include_directories(needle_mpc_test_reference PUBLIC ${PROJECT_SOURCE_DIR})
needle_add_gtest(test_mpc_randomised SOURCES test_mpc_randomised.cpp
  LIBS needle_mpc_test_oracle needle_mpc_test_reference LABELS "unit;oracle")
