add_subdirectory(mdvrp)
