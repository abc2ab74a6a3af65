# needle_trace: the project's motion trace reader/writer (host library, also cross-built for tests).
add_library(needle_trace STATIC trace.cpp)
target_include_directories(needle_trace PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_trace PRIVATE needle_warnings)
