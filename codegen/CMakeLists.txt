# codegen: offline host tools. Each sub-folder is one tool or library; folders that other
# owners add (mpc, path) are picked up when they exist.
foreach(module trace param_file gp mpc path)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
