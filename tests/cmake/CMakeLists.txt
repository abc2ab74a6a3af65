# The firmware's module link graph against its sources' #include lines (check_module_links.py).
# The graph is read from the targets themselves at generate time, so a link or source added in
# any firmware/<module>/CMakeLists.txt is seen without editing this file.
set(graph_file ${CMAKE_CURRENT_BINARY_DIR}/firmware_module_graph.txt)
get_target_property(module_targets needle_firmware INTERFACE_LINK_LIBRARIES)
set(graph_lines "")
foreach(target IN LISTS module_targets)
  string(APPEND graph_lines
    "target ${target}\n"
    "source_dir $<TARGET_PROPERTY:${target},SOURCE_DIR>\n"
    "links $<JOIN:$<TARGET_PROPERTY:${target},LINK_LIBRARIES>, >\n"
    "sources $<JOIN:$<TARGET_PROPERTY:${target},SOURCES>, >\n")
endforeach()
file(GENERATE OUTPUT ${graph_file} CONTENT "${graph_lines}")

find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME test_firmware_module_links
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_module_links.py
          --graph ${graph_file} --firmware ${PROJECT_SOURCE_DIR}/firmware)
set_tests_properties(test_firmware_module_links PROPERTIES LABELS "unit" TIMEOUT 60)
