add_library(needle_test_support STATIC alloc_counter.cpp test_data.cpp)
target_include_directories(needle_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(needle_test_support PUBLIC
  NEEDLE_TEST_DATA_DIR="${NEEDLE_TEST_DATA_DIR}"
  $<$<BOOL:${NEEDLE_SANITIZE}>:NEEDLE_SANITIZER_BUILD>)
target_link_libraries(needle_test_support PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json GTest::gtest
  PRIVATE needle_warnings)

# Exact bit lengths of CAN frames on the wire, for bus-load figures of the CAN and HAL tests.
add_library(needle_test_can_bus_load STATIC can_bus_load.cpp)
target_link_libraries(needle_test_can_bus_load PUBLIC needle_can PRIVATE needle_warnings)
