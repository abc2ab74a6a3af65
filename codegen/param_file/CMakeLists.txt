# needle_param_file: versioned + checksummed parameter files (host library, payload-agnostic;
# the GP fit, path planner and MPC tables use it). Also cross-built for its tests.
find_package(nlohmann_json 3 REQUIRED)
add_library(needle_param_file STATIC param_file.cpp)
target_include_directories(needle_param_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_param_file PUBLIC nlohmann_json::nlohmann_json PRIVATE needle_warnings)
