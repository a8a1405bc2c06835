add_subdirectory(tsp)
