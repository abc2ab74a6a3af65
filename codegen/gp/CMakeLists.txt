# codegen/gp: the GP hyperparameter fit (needle_gp_fit: likelihood, LBFGS-B fit, parameter file,
# evaluation engine) and the gp_fit / gp_eval commands.
#
# LBFGSpp is header-only and architecture independent: the cross build takes Debian's copy
# through a private include directory holding only its headers (never all of /usr/include).
find_path(NEEDLE_LBFGSPP_HEADER_DIR LBFGSB.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH)
if(NOT NEEDLE_LBFGSPP_HEADER_DIR)
  message(STATUS "LBFGSpp not found (apt-get install liblbfgspp-dev): GP fit and gp_eval not built")
  return()
endif()
set(lbfgspp_include ${CMAKE_CURRENT_BINARY_DIR}/lbfgspp_include)
file(MAKE_DIRECTORY ${lbfgspp_include})
file(CREATE_LINK ${NEEDLE_LBFGSPP_HEADER_DIR}/LBFGSB.h ${lbfgspp_include}/LBFGSB.h SYMBOLIC)
file(CREATE_LINK ${NEEDLE_LBFGSPP_HEADER_DIR}/LBFGSpp ${lbfgspp_include}/LBFGSpp SYMBOLIC)

find_package(nlohmann_json 3 REQUIRED)
add_library(needle_gp_fit STATIC
  window_likelihood.cpp hyperparameter_fit.cpp gp_parameter_file.cpp trace_fit.cpp baseline_predictors.cpp gp_evaluation.cpp)
target_include_directories(needle_gp_fit PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(needle_gp_fit SYSTEM PRIVATE ${lbfgspp_include})
target_link_libraries(needle_gp_fit PUBLIC needle_firmware needle_trace needle_param_file nlohmann_json::nlohmann_json
  PRIVATE needle_warnings)

if(NOT CMAKE_CROSSCOMPILING)
  find_package(CLI11 REQUIRED)
  add_executable(gp_fit gp_fit_main.cpp)
  target_link_libraries(gp_fit PRIVATE needle_gp_fit CLI11::CLI11 needle_warnings)
  add_executable(gp_eval gp_eval_main.cpp)
  target_link_libraries(gp_eval PRIVATE needle_gp_fit CLI11::CLI11 needle_warnings)
endif()
