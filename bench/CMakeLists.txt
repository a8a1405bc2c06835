add_executable(cairn-bench-mesh mesh_bench.cpp)
target_link_libraries(cairn-bench-mesh PRIVATE cairn::mesh CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-mesh)

add_executable(cairn-bench-sim sim_bench.cpp)
target_link_libraries(cairn-bench-sim PRIVATE cairn::sim CLI11::CLI11 nlohmann_json::nlohmann_json)
cairn_warnings(cairn-bench-sim)
