# codegen: offline host tools. Each sub-folder is one tool or library.
add_subdirectory(trace)
add_subdirectory(param_file)
add_subdirectory(gp)
add_subdirectory(mpc)
add_subdirectory(path)
