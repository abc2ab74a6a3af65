# Tests. Every test carries ctest labels saying what it is:
#   unit     : one module against analytic solutions, finite differences, invariants
#   oracle   : checked against independent reference data (tests/data, sources named there)
#   alloc    : zero heap allocations around the firmware's hot functions
#   vcan     : against a real kernel vcan0 (natively or inside User-Mode Linux)
#   cross    : cross-built image checks (Cortex-M7 symbols, QEMU runs)
#   timing   : instruction-count budgets (callgrind; on the Cortex-M7 QEMU's instruction counter)
#   fault    : fault-injection scenarios
#   fuzz     : bounded fuzzing runs
# Run one group with `ctest --preset host-debug -L oracle`.

set(NEEDLE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

if(NEEDLE_BARE_METAL)
  add_subdirectory(cross)
  return()
endif()

if(CMAKE_CROSSCOMPILING)
  # No target GoogleTest package on the host: build Debian's GoogleTest sources for the target.
  add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL SYSTEM)
else()
  find_package(GTest REQUIRED)
endif()
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(support)
add_subdirectory(cmake)  # the firmware module link graph against the sources' includes

# needle_add_gtest(<name> SOURCES ... [LIBS ...] LABELS ...)
# One executable = one ctest test; under a cross toolchain ctest runs it through the emulator.
# A gtest carrying a label of NEEDLE_TEST_EXCLUDE_LABELS is left out of the default build: the
# preset's test filter excludes the same labels (CMakePresets.json sets both), so it never runs.
set(NEEDLE_TEST_EXCLUDE_LABELS "" CACHE STRING "Labels whose gtests this build does not build")
function(needle_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} needle_test_support GTest::gtest_main needle_warnings)
  foreach(label IN LISTS ARG_LABELS)
    if(label IN_LIST NEEDLE_TEST_EXCLUDE_LABELS)
      set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
    endif()
  endforeach()
  add_test(NAME ${name} COMMAND ${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
endfunction()

# needle_start_early(<test> <seconds>): a fresh clone has no CTest cost data, so ctest would
# start its longest tests in declaration order and end the run on one of them alone; a COST (the
# seconds measured on the 2-core machine) starts them first. Call it where the test is added.
function(needle_start_early name seconds)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${seconds})
  endif()
endfunction()

# needle_add_instruction_budget(<name> DRIVER <target> BUDGET <instructions> [ARGS ...]
#                               [TIMEOUT <s>])
# needle_add_instruction_budget(<name> DRIVER <target> RUNNER <script> [ARGS ...] [TIMEOUT <s>])
# Gates the worst measured region of a driver (tests/timing/instruction_budget.hpp) under
# callgrind: on BUDGET with tests/timing/run_callgrind_budget.sh, or with a RUNNER script that
# sets its own limit (called as RUNNER <driver> ARGS...). Host, non-sanitizer builds only:
# valgrind counts are repeatable there. Elsewhere no test runs the driver, so it is not built.
function(needle_add_instruction_budget name)
  cmake_parse_arguments(ARG "" "DRIVER;BUDGET;RUNNER;TIMEOUT" "ARGS" ${ARGN})
  if(NOT TARGET "${ARG_DRIVER}")
    message(FATAL_ERROR "${name}: DRIVER '${ARG_DRIVER}' must be a target defined before the call")
  endif()
  if((ARG_BUDGET AND ARG_RUNNER) OR (NOT ARG_BUDGET AND NOT ARG_RUNNER))
    message(FATAL_ERROR "${name}: give either BUDGET or RUNNER")
  endif()
  if(CMAKE_CROSSCOMPILING OR NEEDLE_SANITIZE)
    set_target_properties(${ARG_DRIVER} PROPERTIES EXCLUDE_FROM_ALL TRUE)
    return()
  endif()
  if(ARG_RUNNER)
    set(runner ${ARG_RUNNER})
  else()
    set(runner ${PROJECT_SOURCE_DIR}/tests/timing/run_callgrind_budget.sh ${name} ${ARG_BUDGET})
  endif()
  add_test(NAME ${name} COMMAND bash ${runner} $<TARGET_FILE:${ARG_DRIVER}> ${ARG_ARGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 1200)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "timing" TIMEOUT ${ARG_TIMEOUT})
endfunction()

# Benchmarks and hand-run studies report optimised host figures: no sanitizer or cross build.
if(CMAKE_CROSSCOMPILING OR NEEDLE_SANITIZE)
  set(NEEDLE_BUILD_HAND_RUN_TOOLS OFF)
else()
  set(NEEDLE_BUILD_HAND_RUN_TOOLS ON)
endif()

add_subdirectory(robot)
add_subdirectory(gp)
add_subdirectory(mpc)
add_subdirectory(clik)
add_subdirectory(can)
add_subdirectory(hal)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(codegen)
add_subdirectory(integration)
add_subdirectory(timing)
add_subdirectory(fault)
add_subdirectory(fuzz)
add_subdirectory(display)
add_subdirectory(browser)

if(NEEDLE_BUILD_HAND_RUN_TOOLS)
  add_subdirectory(bench)
endif()
