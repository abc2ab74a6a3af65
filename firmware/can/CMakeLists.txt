# needle::can -- frames, CiA 301/402 conventions, codec with E2E protection, drive state machine,
# tracker sample reassembly, bus-load arithmetic. Shared by firmware, HAL and simulator.
target_sources(needle_firmware PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/bus_load.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cia402.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cia402_drive.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/e2e.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tracker_assembler.cpp)
