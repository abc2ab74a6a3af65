# Tests of the offline path planner and its intervention files (codegen/path). The planned paths
# come from the CLIK tests' helpers (tests/clik/clik_test_helpers.hpp).
needle_add_gtest(test_speed_profile SOURCES test_speed_profile.cpp
  LIBS needle_path_planner LABELS "unit")
needle_add_gtest(test_path_planner SOURCES test_path_planner.cpp
  LIBS needle_path_planner LABELS "unit" TIMEOUT 1200)
if(TARGET needle_path_file)
  needle_add_gtest(test_path_file SOURCES test_path_file.cpp
    LIBS needle_path_file LABELS "unit" TIMEOUT 1200)
  target_compile_definitions(test_path_file PRIVATE
    NEEDLE_DEFAULT_INTERVENTION_FILE="${PROJECT_SOURCE_DIR}/codegen/path/default_intervention.json")
endif()
