# Tests of the host-side libraries under codegen/ (trace format, parameter files); the offline GP
# fit and the path planner have their own folders.
add_subdirectory(gp)
add_subdirectory(path)

needle_add_gtest(test_trace SOURCES test_trace.cpp LIBS needle_trace LABELS "unit")
needle_add_gtest(test_param_file SOURCES test_param_file.cpp LIBS needle_param_file LABELS "unit")

# The MPC constants generator (codegen/mpc), where it is built with the project (host builds).
if(TARGET needle_mpc_codegen_lib)
  needle_add_gtest(test_mpc_codegen SOURCES test_mpc_codegen.cpp LIBS needle_mpc_codegen_lib needle_firmware
    LABELS "unit")
  target_compile_definitions(test_mpc_codegen PRIVATE
    NEEDLE_MPC_INPUTS_PATH="${PROJECT_SOURCE_DIR}/codegen/mpc/mpc_problem.json"
    NEEDLE_MPC_GENERATOR_PATH="$<TARGET_FILE:needle_mpc_codegen>")
  add_dependencies(test_mpc_codegen needle_mpc_codegen)
endif()
