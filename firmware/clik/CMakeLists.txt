# Online reference generation: Cartesian reference composition and CLIK over the MPC horizon.
add_library(needle_clik STATIC)
target_link_libraries(needle_clik
  PUBLIC needle_common needle_robot needle_gp Eigen3::Eigen
  PRIVATE needle_firmware_rules)

target_sources(needle_clik PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/clik_parameters.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/target_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/damped_least_squares.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clik_horizon.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/path_window.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gp_motion_adapter.cpp)
