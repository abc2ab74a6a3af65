# Operator display: the lock-free ring between the control loop and the display
# thread, the frame stream, and the read-only server.
if(NOT TARGET needle_display)
  return()
endif()
needle_add_gtest(test_display_ring SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_spsc_ring.cpp LIBS needle_display LABELS "unit;alloc")
needle_add_gtest(test_display_server SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_display_server.cpp LIBS needle_display PkgConfig::CPP_HTTPLIB
  LABELS "unit" TIMEOUT 120)
needle_add_gtest(test_display_flood SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_display_flood.cpp LIBS needle_display PkgConfig::CPP_HTTPLIB
  LABELS "unit" TIMEOUT 120)

# The controller's worst step() with the display on and a client attached vs off (< 1 %), over
# 8 s of the closed loop (window fill and approach: 1600 steps, each run under callgrind twice).
# run_display_instructions.sh holds the 1 % limit; needle_add_instruction_budget skips sanitizer
# builds.
add_executable(display_budget_driver ${CMAKE_CURRENT_LIST_DIR}/display_budget_driver.cpp)
target_compile_definitions(display_budget_driver PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  NEEDLE_DISPLAY_WWW_DIR="${NEEDLE_DISPLAY_WWW_DIR}")
target_link_libraries(display_budget_driver PRIVATE needle_display needle_runner PkgConfig::CPP_HTTPLIB needle_warnings)
if(TARGET needle_display_page)
  add_dependencies(display_budget_driver needle_display_page)
endif()
needle_add_instruction_budget(display_step_instructions DRIVER display_budget_driver
  RUNNER ${CMAKE_CURRENT_LIST_DIR}/run_display_instructions.sh
  ARGS 8 ${PROJECT_SOURCE_DIR}/tests/data/closed_loop_gp_parameters.json TIMEOUT 1800)
needle_start_early(display_step_instructions 70)
