add_library(needle_control STATIC)
target_link_libraries(needle_control
  PUBLIC needle_common needle_robot needle_gp needle_mpc needle_can needle_clik Eigen3::Eigen
  PRIVATE needle_firmware_rules)

target_sources(needle_control PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/supervisor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/outlier_gate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/path_progress.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/predicted_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/prediction_smoother.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller_record.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller_instance.cpp)
