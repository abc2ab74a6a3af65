# sim_host: the simulator and host runner. Each sub-folder adds itself when it exists
# (motion: synthetic breathing; sim and runner come from their owners).
foreach(module motion sim runner display)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/CMakeLists.txt)  # CAN nodes (hal owner)
  add_subdirectory(nodes)
endif()
add_subdirectory(robot_demo)
