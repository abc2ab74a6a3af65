# Operator display: read-only HTTP + server-sent-events server fed by the control
# loop through a lock-free ring, and its page (one HTML + one JS file, uPlot from npm copied
# next to it: no CDN, works offline). Host only.
if(CMAKE_CROSSCOMPILING)
  return()
endif()
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(CPP_HTTPLIB IMPORTED_TARGET GLOBAL cpp-httplib)
endif()
if(NOT CPP_HTTPLIB_FOUND)
  message(STATUS "sim_host/display: libcpp-httplib-dev not found (toolchains/install-deps.sh); not built")
  return()
endif()
find_package(nlohmann_json 3 REQUIRED)

add_library(needle_display STATIC
  sample_builder.cpp
  display_state.cpp
  frame_stream.cpp
  display_server.cpp
  pacer.cpp)
target_include_directories(needle_display PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(needle_display PUBLIC needle_sim needle_firmware nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::CPP_HTTPLIB needle_warnings)

# The page in the build tree: our two files plus uPlot's, installed by `npm ci` from the lock file.
set(NEEDLE_DISPLAY_WWW_DIR ${CMAKE_CURRENT_BINARY_DIR}/www CACHE INTERNAL "operator display page")
set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(uplot_dist ${npm_dir}/node_modules/uplot/dist)
find_program(NPM_PROGRAM npm)
if(NPM_PROGRAM)
  add_custom_command(
    OUTPUT ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css
    COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}
    COMMAND ${NPM_PROGRAM} ci --prefix ${npm_dir} --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "npm ci: uPlot for the operator display"
    VERBATIM)
  set(page_files ${NEEDLE_DISPLAY_WWW_DIR}/index.html ${NEEDLE_DISPLAY_WWW_DIR}/display.js
    ${NEEDLE_DISPLAY_WWW_DIR}/uPlot.iife.min.js ${NEEDLE_DISPLAY_WWW_DIR}/uPlot.min.css)
  add_custom_command(
    OUTPUT ${page_files}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${NEEDLE_DISPLAY_WWW_DIR}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/www/index.html ${CMAKE_CURRENT_SOURCE_DIR}/www/display.js
            ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css ${NEEDLE_DISPLAY_WWW_DIR}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/www/index.html ${CMAKE_CURRENT_SOURCE_DIR}/www/display.js
            ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css
    COMMENT "operator display page -> ${NEEDLE_DISPLAY_WWW_DIR}"
    VERBATIM)
  add_custom_target(needle_display_page ALL DEPENDS ${page_files})
else()
  message(STATUS "sim_host/display: npm not found; the display page (uPlot) is not built")
endif()

# The runner's --display option (needle_insertion is defined in sim_host/runner).
if(TARGET needle_insertion)
  find_package(CLI11 CONFIG REQUIRED)
  add_library(needle_display_cli STATIC display_option.cpp)
  target_compile_definitions(needle_display_cli PRIVATE NEEDLE_DISPLAY_WWW_DIR="${NEEDLE_DISPLAY_WWW_DIR}")
  target_link_libraries(needle_display_cli PUBLIC needle_display needle_runner CLI11::CLI11 PRIVATE needle_warnings)
  target_link_libraries(needle_insertion PRIVATE needle_display_cli)
  target_compile_definitions(needle_insertion PRIVATE NEEDLE_HAVE_DISPLAY)
  if(TARGET needle_display_page)
    add_dependencies(needle_insertion needle_display_page)
  endif()
endif()
