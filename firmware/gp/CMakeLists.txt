# GP reference prediction: six sliding-window quasi-periodic GPs (see motion_predictor.hpp).
add_library(needle_gp STATIC)
target_link_libraries(needle_gp PUBLIC needle_common Eigen3::Eigen PRIVATE needle_firmware_rules)

target_sources(needle_gp PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/quasi_periodic_kernel.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sliding_cholesky.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sliding_window_gp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pose_coordinates.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/hermite_horizon.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/breathing_phase_clock.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lagged_autoregression.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/prediction_stack.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/motion_predictor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/band_calibration.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/innovation_calibration.cpp)
