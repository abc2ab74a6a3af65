# Google Benchmark binaries (host only): every bench_<name>.cpp here becomes bench_<name>.
# Each benchmark reports its figure next to a baseline measured in the same run.
find_package(benchmark REQUIRED)
file(GLOB NEEDLE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${NEEDLE_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE needle_firmware benchmark::benchmark needle_warnings)
  if(TARGET needle_codegen_lib)
    target_link_libraries(${name} PRIVATE needle_codegen_lib)
  endif()
endforeach()
# The MPC benchmark runs the oracle's scenarios (tests/mpc/mpc_oracle_data.hpp).
if(TARGET bench_mpc AND TARGET needle_mpc_test_oracle)
  target_link_libraries(bench_mpc PRIVATE needle_mpc_test_oracle)
endif()
