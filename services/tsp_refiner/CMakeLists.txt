add_subdirectory(tsp)
add_subdirectory(refiner)
add_subdirectory(service)
