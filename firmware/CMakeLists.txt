# The control core: pure computation over fixed-size types. No I/O, no heap, no exceptions,
# no RTTI. Built for the host, aarch64 Linux and bare-metal Cortex-M7.
#
# One static library per module folder (needle_<module>, made in the folder's CMakeLists.txt),
# each linking only the modules its sources include, so the link graph holds the layering:
#   common <- robot, gp, mpc, can;  robot + gp <- clik;  all of them <- control.
# tests/cmake/check_module_links.py checks that graph against the sources' #include lines.
# Includes are rooted at the repository top: #include "firmware/robot/...".
add_subdirectory(common)
add_subdirectory(robot)
add_subdirectory(gp)
add_subdirectory(mpc)
add_subdirectory(can)
add_subdirectory(clik)
add_subdirectory(control)

# The whole core, for the code outside firmware/ (hal, sim_host, codegen, tests, target images).
add_library(needle_firmware INTERFACE)
target_link_libraries(needle_firmware INTERFACE
  needle_common needle_robot needle_gp needle_mpc needle_can needle_clik needle_control)

add_subdirectory(target/timing)

if(NEEDLE_BARE_METAL)
  add_subdirectory(target/cortex_m7)
endif()
