# needle::can -- frames, CiA 301/402 conventions, codec with E2E protection, drive state machine,
# tracker sample reassembly. Shared by firmware, HAL and simulator.
#
# The frame layouts come from codegen/can/frame_table.json: the build runs the generator (a
# python3 script, so host and cross builds alike run it on the build host) and regenerates the
# header when the table or the generator change.
add_library(needle_can STATIC)
target_link_libraries(needle_can PUBLIC needle_common Eigen3::Eigen PRIVATE needle_firmware_rules)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(NEEDLE_CAN_TABLE ${PROJECT_SOURCE_DIR}/codegen/can/frame_table.json)
set(NEEDLE_CAN_GENERATOR ${PROJECT_SOURCE_DIR}/codegen/can/generate_can_layout.py)
set(NEEDLE_CAN_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(NEEDLE_CAN_HEADER ${NEEDLE_CAN_GENERATED_DIR}/firmware/can/generated/needle_bus_layout.hpp)
add_custom_command(
  OUTPUT ${NEEDLE_CAN_HEADER}
  COMMAND Python3::Interpreter ${NEEDLE_CAN_GENERATOR} ${NEEDLE_CAN_TABLE} --header ${NEEDLE_CAN_HEADER}
  DEPENDS ${NEEDLE_CAN_TABLE} ${NEEDLE_CAN_GENERATOR}
  COMMENT "Generating the CAN frame layout from codegen/can/frame_table.json"
  VERBATIM)
add_custom_target(needle_can_layout DEPENDS ${NEEDLE_CAN_HEADER})
add_dependencies(needle_can needle_can_layout)
target_include_directories(needle_can PUBLIC ${NEEDLE_CAN_GENERATED_DIR})

target_sources(needle_can PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cia402.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cia402_drive.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/e2e.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/signal_codec.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tracker_assembler.cpp)
