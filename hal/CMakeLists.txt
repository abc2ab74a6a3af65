# hal: CAN port interface, in-process bus, SocketCAN backend, CANopen master, robot interface.
add_library(needle_hal STATIC
  port/can_port.cpp
  port/in_process_bus.cpp
  port/candump_log.cpp
  canopen/drive_configuration.cpp
  canopen/canopen_master.cpp
  robot/robot_interface.cpp
  robot/buffered_io.cpp
  robot/control_cycle.cpp
  robot/can_controller_io.cpp
  robot/real_time.cpp)
target_include_directories(needle_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_hal PUBLIC needle_firmware PRIVATE needle_warnings)
find_package(Threads REQUIRED)
target_link_libraries(needle_hal PUBLIC Threads::Threads)

# SocketCAN exists on Linux only (native and cross builds).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_sources(needle_hal PRIVATE socketcan/socketcan_port.cpp)
  target_compile_definitions(needle_hal PUBLIC NEEDLE_HAVE_SOCKETCAN)
  # libsocketcan (Debian libsocketcan-dev) restarts real controllers after bus-off; optional.
  find_library(NEEDLE_LIBSOCKETCAN socketcan)
  find_path(NEEDLE_LIBSOCKETCAN_INCLUDE libsocketcan.h)
  if(NEEDLE_LIBSOCKETCAN AND NEEDLE_LIBSOCKETCAN_INCLUDE)
    target_compile_definitions(needle_hal PRIVATE NEEDLE_HAVE_LIBSOCKETCAN)
    target_link_libraries(needle_hal PRIVATE ${NEEDLE_LIBSOCKETCAN})
  endif()
endif()

set(NEEDLE_WITH_VCAN0 ${CMAKE_CURRENT_SOURCE_DIR}/socketcan/with_vcan0.sh CACHE INTERNAL "vcan0 wrapper")
set(NEEDLE_DBC_FILE ${CMAKE_CURRENT_SOURCE_DIR}/dbc/needle_bus.dbc CACHE INTERNAL "needle bus DBC")
