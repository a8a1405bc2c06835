add_executable(cairn-bench-mesh mesh_bench.cpp)
target_link_libraries(cairn-bench-mesh PRIVATE cairn::mesh CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-mesh)

add_executable(cairn-bench-sim sim_bench.cpp)
target_link_libraries(cairn-bench-sim PRIVATE cairn::sim CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-sim)

find_package(PCL 1.13 CONFIG REQUIRED COMPONENTS common filters registration)
add_executable(cairn-bench-localization localization_bench.cpp)
target_link_libraries(cairn-bench-localization PRIVATE cairn::mapper cairn::registration cairn::pose_graph cairn::place_recognition cairn::sim cairn::cloud_io ${PCL_LIBRARIES}
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(cairn-bench-localization SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
cairn_warnings(cairn-bench-localization)
target_compile_options(cairn-bench-localization PRIVATE -Wno-array-bounds)  # inside PCL/Eigen SSE headers


add_executable(cairn-bench-planning planning_bench.cpp)
target_link_libraries(cairn-bench-planning PRIVATE cairn::tsp cairn::mdvrp cairn::refiner CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-planning)

add_executable(cairn-bench-mapping mapping_bench.cpp)
target_link_libraries(cairn-bench-mapping PRIVATE cairn::team_run cairn::report cairn::mesh CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-mapping)

find_package(benchmark CONFIG REQUIRED)
add_executable(cairn-bench-map map_bench.cpp)
target_link_libraries(cairn-bench-map PRIVATE cairn::topo cairn::registration cairn::sim benchmark::benchmark)
cairn_warnings(cairn-bench-map)
