target_sources(needle_firmware PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/supervisor.cpp)
