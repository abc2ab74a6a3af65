cmake_minimum_required(VERSION 3.25)
project(needle_mpc VERSION 0.1.0 LANGUAGES C CXX ASM)

# GP-predicted references for MPC on a 7-DOF surgical robot (KUKA LBR Med 7 R800).
#
# Targets:
#   host     : firmware core + HAL + simulator + codegen + tests (default)
#   aarch64  : the same, cross-built, tests run under qemu-aarch64
#   cortex-m7: firmware core only, linked into a bare-metal image (NEEDLE_BARE_METAL)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(NEEDLE_BARE_METAL "Build only the firmware image for a bare-metal target" OFF)
option(NEEDLE_BUILD_TESTS "Build the tests" ON)
option(NEEDLE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Warnings for the project's own code (third-party headers come in as SYSTEM includes).
add_library(needle_warnings INTERFACE)
target_compile_options(needle_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align -Wunused -Werror)

# Rules of the firmware core: no exceptions, no RTTI, fixed-size Eigen only.
add_library(needle_firmware_rules INTERFACE)
target_compile_options(needle_firmware_rules INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>)
target_compile_definitions(needle_firmware_rules INTERFACE EIGEN_NO_MALLOC)
target_link_libraries(needle_firmware_rules INTERFACE needle_warnings)

if(NOT NEEDLE_BARE_METAL)
  # Every host/aarch64 translation unit sees the same Eigen configuration (ODR):
  # EIGEN_RUNTIME_NO_MALLOC lets tests forbid Eigen heap use at run time, in any build type.
  add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
endif()

if(NEEDLE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # GCC 12's flow analysis under the sanitizers reports false maybe-uninitialized inside libstdc++
  # (<regex>'s std::function states); the release build keeps the warning as an error.
  add_compile_options(-Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(firmware)

if(NOT NEEDLE_BARE_METAL)
  add_subdirectory(hal)
  add_subdirectory(codegen)
  add_subdirectory(hal/app)  # the product process: needs codegen's file readers
  add_subdirectory(sim_host)
endif()

if(NEEDLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
