# Robot model of the KUKA LBR Med 7 R800: kinematics, rigid-body dynamics, friction, limits.
add_library(needle_robot STATIC)
target_link_libraries(needle_robot PUBLIC needle_common Eigen3::Eigen PRIVATE needle_firmware_rules)

target_sources(needle_robot PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/pose.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rotation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kinematics.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dynamics_parameters.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/parameter_sets.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/friction.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dynamics.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/joint_limits.cpp)
