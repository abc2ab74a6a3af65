# Generator of the tracking MPC's constants (host tool). Builds inside the project, or alone
# (cmake -S codegen/mpc) with the host compiler when the project itself is cross-built: see
# firmware/mpc/CMakeLists.txt, which runs it to make the generated header.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(needle_mpc_codegen LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  set(NEEDLE_MPC_CODEGEN_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
elseif(CMAKE_CROSSCOMPILING)
  return()  # a cross build uses the host-built generator (firmware/mpc/CMakeLists.txt)
else()
  set(NEEDLE_MPC_CODEGEN_ROOT ${PROJECT_SOURCE_DIR})
endif()
find_package(nlohmann_json 3 REQUIRED)

add_library(needle_mpc_codegen_lib STATIC mpc_constants.cpp)
target_include_directories(needle_mpc_codegen_lib PUBLIC ${NEEDLE_MPC_CODEGEN_ROOT})
target_link_libraries(needle_mpc_codegen_lib PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
if(TARGET needle_warnings)
  target_link_libraries(needle_mpc_codegen_lib PRIVATE needle_warnings)
endif()

add_executable(needle_mpc_codegen mpc_codegen_main.cpp)
target_link_libraries(needle_mpc_codegen PRIVATE needle_mpc_codegen_lib)
