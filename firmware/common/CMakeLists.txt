add_library(needle_common STATIC)
# Includes are rooted at the repository top; every module links needle_common.
target_include_directories(needle_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_common PUBLIC Eigen3::Eigen PRIVATE needle_firmware_rules)

target_sources(needle_common PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/version.cpp)
