# Tracking MPC. Its constants come from the generator in codegen/mpc, run at build
# time on codegen/mpc/mpc_problem.json; the header is regenerated when the inputs or the
# generator change. A cross build (aarch64, Cortex-M7) builds the generator with the host
# compiler first (ExternalProject), so no manual step is needed.
add_library(needle_mpc STATIC)
target_link_libraries(needle_mpc PUBLIC needle_common Eigen3::Eigen PRIVATE needle_firmware_rules)

set(NEEDLE_MPC_INPUTS ${PROJECT_SOURCE_DIR}/codegen/mpc/mpc_problem.json)
set(NEEDLE_MPC_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(NEEDLE_MPC_HEADER ${NEEDLE_MPC_GENERATED_DIR}/firmware/mpc/generated/mpc_constants.hpp)
file(GLOB NEEDLE_MPC_CODEGEN_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/codegen/mpc/*.cpp
     ${PROJECT_SOURCE_DIR}/codegen/mpc/*.hpp)

if(CMAKE_CROSSCOMPILING OR NEEDLE_BARE_METAL)
  include(ExternalProject)
  set(host_dir ${CMAKE_BINARY_DIR}/host_codegen_mpc)
  ExternalProject_Add(needle_mpc_codegen_host
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/codegen/mpc
    BINARY_DIR ${host_dir}
    CMAKE_ARGS -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=cc -DCMAKE_CXX_COMPILER=c++
               -DCMAKE_TOOLCHAIN_FILE= -DEigen3_DIR=/usr/share/eigen3/cmake
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    BUILD_BYPRODUCTS ${host_dir}/needle_mpc_codegen)
  set(generator ${host_dir}/needle_mpc_codegen)
  set(generator_depends needle_mpc_codegen_host ${host_dir}/needle_mpc_codegen)
else()
  set(generator $<TARGET_FILE:needle_mpc_codegen>)
  set(generator_depends needle_mpc_codegen)
endif()

add_custom_command(
  OUTPUT ${NEEDLE_MPC_HEADER}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${NEEDLE_MPC_GENERATED_DIR}/firmware/mpc/generated
  COMMAND ${generator} ${NEEDLE_MPC_INPUTS} ${NEEDLE_MPC_HEADER}
  DEPENDS ${generator_depends} ${NEEDLE_MPC_INPUTS} ${NEEDLE_MPC_CODEGEN_SOURCES}
  COMMENT "Generating MPC constants from codegen/mpc/mpc_problem.json"
  VERBATIM)
add_custom_target(needle_mpc_constants DEPENDS ${NEEDLE_MPC_HEADER})
add_dependencies(needle_mpc needle_mpc_constants)
target_include_directories(needle_mpc PUBLIC ${NEEDLE_MPC_GENERATED_DIR})

target_sources(needle_mpc PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/active_set_polish.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/augmented_lagrangian.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/box_face_solve.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dense_factorisation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/face_riccati.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fast_gradient.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/horizon_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/joint_qp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/projected_newton.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/qp_certificate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tracking_mpc.cpp)
