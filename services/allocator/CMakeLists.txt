add_subdirectory(mdvrp)
add_subdirectory(service)
