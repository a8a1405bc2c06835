add_subdirectory(common)
add_subdirectory(diag)
add_subdirectory(tsp_refiner)
add_subdirectory(mapping)
