target_sources(needle_firmware PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/supervisor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/outlier_gate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/path_progress.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/predicted_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/prediction_smoother.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller_record.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/controller_instance.cpp)
