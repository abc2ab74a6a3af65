# Online reference generation: Cartesian reference composition and CLIK over the MPC horizon.
target_sources(needle_firmware PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/clik_parameters.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/target_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/damped_least_squares.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clik_horizon.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/path_window.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gp_motion_adapter.cpp)
