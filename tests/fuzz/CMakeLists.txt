# Fuzzing of every reader of outside data: the CAN frame decoders (with the E2E check, tracker
# reassembly and CiA 402 machines), the trace reader, the parameter-file reader, the GP
# parameter-set reader and the simulator scenario reader. See tests/fuzz/README.md.
#
# Every preset (any compiler): test_fuzz_regressions runs the targets' bodies over the committed
# seed corpora and regression inputs, plus one GTest per bug found (labels unit;fuzz), so a
# crash found once stays fixed.
#
# NEEDLE_FUZZ=ON with clang: one libFuzzer executable per target (fuzz_<target>), built from its
# own ASan+UBSan+coverage-instrumented copy of the code under test, and one ctest test per
# target running it for NEEDLE_FUZZ_SECONDS on a scratch copy of its seeds (label fuzz).
option(NEEDLE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
set(NEEDLE_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz ctest test runs its fuzzer")

set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(fuzz_target_sources fuzz_can_frames.cpp fuzz_trace.cpp fuzz_param_file.cpp fuzz_scenario.cpp)
set(fuzz_target_libs needle_firmware needle_trace needle_param_file needle_sim)
if(TARGET needle_gp_fit)
  list(APPEND fuzz_target_sources fuzz_gp_parameters.cpp)
  list(APPEND fuzz_target_libs needle_gp_fit)
endif()

needle_add_gtest(test_fuzz_regressions SOURCES test_fuzz_replay.cpp test_fuzz_regressions.cpp ${fuzz_target_sources}
  LIBS ${fuzz_target_libs} LABELS "unit;fuzz")
target_compile_definitions(test_fuzz_regressions PRIVATE NEEDLE_FUZZ_DIR="${fuzz_dir}"
  $<$<TARGET_EXISTS:needle_gp_fit>:NEEDLE_FUZZ_HAVE_GP>)

if(NOT NEEDLE_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "NEEDLE_FUZZ needs a native clang build (libFuzzer): CC=clang CXX=clang++ cmake ...")
endif()

# Coverage + sanitizers for the code under test; the fuzzer driver itself is linked last.
add_library(needle_fuzz_flags INTERFACE)
target_compile_options(needle_fuzz_flags INTERFACE
  -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
target_link_options(needle_fuzz_flags INTERFACE -fsanitize=address,undefined)

# Instrumented copies of the readers (the project's own libraries stay uninstrumented).
set(src ${PROJECT_SOURCE_DIR})
add_library(needle_fuzz_can STATIC
  ${src}/firmware/can/codec.cpp ${src}/firmware/can/e2e.cpp ${src}/firmware/can/tracker_assembler.cpp
  ${src}/firmware/can/cia402.cpp ${src}/firmware/can/cia402_drive.cpp ${src}/firmware/can/signal_codec.cpp)
# The frame layouts come from the header generated from codegen/can/frame_table.json
# (firmware/can/CMakeLists.txt), into the build tree's generated/ folder.
target_include_directories(needle_fuzz_can PUBLIC ${src} ${CMAKE_BINARY_DIR}/generated)
add_dependencies(needle_fuzz_can needle_can_layout)
target_link_libraries(needle_fuzz_can PUBLIC Eigen3::Eigen needle_fuzz_flags PRIVATE needle_firmware_rules)

add_library(needle_fuzz_trace STATIC ${src}/codegen/trace/trace.cpp)
target_include_directories(needle_fuzz_trace PUBLIC ${src})
target_link_libraries(needle_fuzz_trace PUBLIC needle_fuzz_flags PRIVATE needle_warnings)

add_library(needle_fuzz_param_file STATIC ${src}/codegen/param_file/param_file.cpp)
target_include_directories(needle_fuzz_param_file PUBLIC ${src})
target_link_libraries(needle_fuzz_param_file PUBLIC nlohmann_json::nlohmann_json needle_fuzz_flags PRIVATE needle_warnings)

# fuzz_<name>: libFuzzer executable of fuzz_<name>.cpp + its ctest test.
function(needle_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} libfuzzer_entry.cpp fuzz_${name}.cpp ${ARG_SOURCES})
  target_compile_definitions(fuzz_${name} PRIVATE NEEDLE_FUZZ_TARGET=${name})
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS} needle_fuzz_flags needle_warnings)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${name}
    COMMAND bash ${fuzz_dir}/run_fuzz.sh --binary $<TARGET_FILE:fuzz_${name}>
            --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name} ${name} ${NEEDLE_FUZZ_SECONDS})
  math(EXPR timeout "${NEEDLE_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz_${name} PROPERTIES LABELS "fuzz" TIMEOUT ${timeout})
endfunction()

needle_add_fuzzer(can_frames LIBS needle_fuzz_can)
needle_add_fuzzer(trace LIBS needle_fuzz_trace)
needle_add_fuzzer(param_file LIBS needle_fuzz_param_file)
if(TARGET needle_gp_fit)
  # The reader instrumented; the firmware's hyperparameter check comes from needle_firmware.
  needle_add_fuzzer(gp_parameters SOURCES ${src}/codegen/gp/gp_parameter_file.cpp
    LIBS needle_fuzz_param_file needle_firmware nlohmann_json::nlohmann_json)
endif()
# The reader instrumented, with the simulator files whose types it fills (not all of
# needle_sim: its CAN nodes and HAL are not needed); robot and breathing from their libraries.
needle_add_fuzzer(scenario SOURCES ${src}/sim_host/sim/scenario.cpp ${src}/sim_host/sim/rigid_body_plant.cpp
  ${src}/sim_host/sim/target_tracker_source.cpp ${src}/sim_host/sim/tracker_faults.cpp
  LIBS needle_motion needle_firmware nlohmann_json::nlohmann_json)

# Writes the can_frames seeds with the project's encoder (see make_can_seeds.cpp).
add_executable(make_can_seeds make_can_seeds.cpp)
target_link_libraries(make_can_seeds PRIVATE needle_fuzz_can needle_warnings)
target_link_options(make_can_seeds PRIVATE -fsanitize=address,undefined)
