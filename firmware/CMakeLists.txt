# The control core: pure computation over fixed-size types. No I/O, no heap, no exceptions,
# no RTTI. Built for the host, aarch64 Linux and bare-metal Cortex-M7.
#
# Each module folder adds its sources to needle_firmware with target_sources() in its own
# CMakeLists.txt; includes are rooted at the repository top: #include "firmware/robot/...".
add_library(needle_firmware STATIC)
target_include_directories(needle_firmware PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_firmware PUBLIC Eigen3::Eigen PRIVATE needle_firmware_rules)

add_subdirectory(common)

foreach(module robot gp mpc clik can control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

add_subdirectory(target/timing)

if(NEEDLE_BARE_METAL)
  add_subdirectory(target/cortex_m7)
endif()
