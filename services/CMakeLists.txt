add_subdirectory(common)
add_subdirectory(diag)
add_subdirectory(mapping)
