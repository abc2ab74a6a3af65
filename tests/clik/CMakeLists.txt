# Tests of the online reference generation (firmware/clik); the offline planner (codegen/path)
# is tested in tests/codegen/path.
# No independent CLIK oracle exists in shared/oracles: the tests use known motions with exact
# derivatives, finite differences, Eigen's SVD pseudo-inverse and invariants.
needle_add_gtest(test_clik_target_motion SOURCES test_clik_target_motion.cpp
  LIBS needle_firmware needle_path_planner LABELS "unit")
needle_add_gtest(test_clik_damped_least_squares SOURCES test_clik_damped_least_squares.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_clik_inputs SOURCES test_clik_inputs.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_clik_singular SOURCES test_clik_singular.cpp
  LIBS needle_firmware needle_path_planner LABELS "unit")
needle_add_gtest(test_clik_alloc SOURCES test_clik_alloc.cpp
  LIBS needle_firmware LABELS "unit;alloc")
needle_add_gtest(test_clik_gp_adapter SOURCES test_clik_gp_adapter.cpp
  LIBS needle_firmware LABELS "unit")
needle_add_gtest(test_clik_tracking SOURCES test_clik_tracking.cpp
  LIBS needle_firmware needle_path_planner LABELS "unit" TIMEOUT 1200)
needle_add_gtest(test_clik_nullspace SOURCES test_clik_nullspace.cpp
  LIBS needle_firmware needle_path_planner LABELS "unit" TIMEOUT 1200)
needle_add_gtest(test_clik_joint_limits SOURCES test_clik_joint_limits.cpp
  LIBS needle_firmware needle_path_planner LABELS "unit")

# Instruction budget of one full horizon (callgrind, host only; see tests/timing). The budget is
# for optimised code: registered in Release builds only (host-release preset, label timing).
if(NOT CMAKE_CROSSCOMPILING AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_executable(clik_budget_driver clik_budget_driver.cpp)
  target_link_libraries(clik_budget_driver PRIVATE needle_firmware needle_warnings)
  needle_add_instruction_budget(clik_horizon_instruction_budget DRIVER clik_budget_driver BUDGET 500000)  # measured 404k (x86-64 -O3)
endif()
