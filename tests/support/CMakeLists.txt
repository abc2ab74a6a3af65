add_library(needle_test_support STATIC alloc_counter.cpp test_data.cpp)
target_include_directories(needle_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(needle_test_support PUBLIC
  NEEDLE_TEST_DATA_DIR="${NEEDLE_TEST_DATA_DIR}"
  $<$<BOOL:${NEEDLE_SANITIZE}>:NEEDLE_SANITIZER_BUILD>)
target_link_libraries(needle_test_support PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json GTest::gtest
  PRIVATE needle_warnings)
